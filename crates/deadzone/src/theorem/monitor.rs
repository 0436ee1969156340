//! The measurement beside the bound: `‖z̃(t_k)‖`, `‖d̃(t_k)‖` and `V(t_k)` of every control
//! instant of a run (36), kept online as the largest values per block of the planned horizon
//! ([`BLOCKS`] blocks, whatever the horizon), so that the largest values after any transient
//! can be read after the run (docs/theorem.md §5).

use crate::sim::Recorder;
use crate::trajectory::Row;

/// The planned horizon is cut into this many blocks of (about) equal length: the largest
/// values after a transient are exact at a block's start, which rounds the transient up by
/// at most `1/BLOCKS` of the horizon. Memory: `4 · 8 · BLOCKS` bytes a run.
pub const BLOCKS: usize = 1000;

/// The largest values of one block of instants (`-∞` while it holds none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// `max ‖z̃_k‖` \[normal-form units\].
    pub z: f64,
    /// `max ‖d̃_k‖` \[units of `u`\].
    pub d: f64,
    /// `max V(t_k)`.
    pub v: f64,
    /// `max |w_k − w_{k−1}|`, the change of `w` over one period (the hold error, §3).
    pub dw: f64,
}

const EMPTY: Block = Block {
    z: f64::NEG_INFINITY,
    d: f64::NEG_INFINITY,
    v: f64::NEG_INFINITY,
    dw: f64::NEG_INFINITY,
};

/// A [`Recorder`] of `‖z̃‖`, `‖d̃‖` and `V = ½(z̃ᵀPz̃ + d̃ᵀΓ⁻¹d̃)` (36), `d̃ = d − d̂`.
#[derive(Debug, Clone, PartialEq)]
pub struct TheoremMonitor {
    rho: usize,
    p: Vec<f64>,
    gamma: [f64; 2],
    d: [f64; 2],
    ts: f64,
    rows: usize,
    len: usize,
    last_w: f64,
    first_v: f64,
    last: Block,
    blocks: Vec<Block>,
}

impl TheoremMonitor {
    /// A monitor of `V` with `P` (`ρ` rows of `ρ`), `Γ = diag(gamma)` and the true widths `d`
    /// (zero where the run has no deadzone).
    pub fn new(p: &[Vec<f64>], gamma: [f64; 2], d: [f64; 2]) -> Self {
        Self {
            rho: p.len(),
            p: p.iter().flatten().copied().collect(),
            gamma,
            d,
            ts: 0.0,
            rows: 0,
            len: 0,
            last_w: f64::NAN,
            first_v: f64::NAN,
            last: EMPTY,
            blocks: Vec::with_capacity(BLOCKS),
        }
    }

    /// `(‖z̃‖, ‖d̃‖, V)` of `ztilde` and `dhat`.
    pub fn values(&self, ztilde: &[f64], dhat: [f64; 2]) -> (f64, f64, f64) {
        let rho = self.rho.min(ztilde.len());
        let mut quad = 0.0;
        for i in 0..rho {
            let mut row = 0.0;
            for j in 0..rho {
                row += self.p[i * self.rho + j] * ztilde[j];
            }
            quad += ztilde[i] * row;
        }
        let dt = [self.d[0] - dhat[0], self.d[1] - dhat[1]];
        let par = dt[0] * dt[0] / self.gamma[0] + dt[1] * dt[1] / self.gamma[1];
        let z = ztilde.iter().map(|v| v * v).sum::<f64>().sqrt();
        (z, dt[0].hypot(dt[1]), 0.5 * (quad + par))
    }

    /// What was measured so far.
    pub fn measured(&self) -> Measured {
        Measured {
            ts: self.ts,
            rows: self.rows,
            len: self.len,
            v0: self.first_v,
            last: self.last,
            blocks: self.blocks.clone(),
        }
    }
}

impl Recorder for TheoremMonitor {
    fn start(&mut self, _n: usize, _rho: usize, ts: f64, rows: usize) {
        self.blocks.clear();
        self.blocks.resize(BLOCKS.min(rows.max(1)), EMPTY);
        (self.ts, self.rows, self.len) = (ts, rows.max(1), 0);
        (self.last_w, self.first_v, self.last) = (f64::NAN, f64::NAN, EMPTY);
    }

    #[inline]
    fn record(&mut self, k: usize, row: &Row<'_>) {
        let (z, d, v) = self.values(row.ztilde, row.dhat);
        let dw = (row.w - self.last_w).abs();
        let b = (k * self.blocks.len() / self.rows).min(self.blocks.len() - 1);
        let m = &mut self.blocks[b];
        m.z = m.z.max(z);
        m.d = m.d.max(d);
        m.v = m.v.max(v);
        if k > 0 {
            m.dw = m.dw.max(dw);
        } else {
            self.first_v = v;
        }
        self.last = Block { z, d, v, dw };
        self.last_w = row.w;
        self.len += 1;
    }
}

/// The measurement of a run ([`TheoremMonitor::measured`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// `T_s` \[s\].
    pub ts: f64,
    /// The instants planned, `N + 1`.
    pub rows: usize,
    /// The instants recorded.
    pub len: usize,
    /// `V(0)`.
    pub v0: f64,
    /// The values at the last instant recorded.
    pub last: Block,
    /// The largest values per block.
    pub blocks: Vec<Block>,
}

/// The largest values after a transient ([`Measured::after`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct After {
    /// The first instant of the window, `t` \[s\].
    pub t_start: f64,
    /// The instants recorded in the window.
    pub samples: usize,
    /// The largest values there (`-∞` for an empty window).
    pub max: Block,
}

impl Measured {
    /// The first instant of block `b`: `⌈b (N + 1) / blocks⌉`.
    fn first(&self, b: usize) -> usize {
        (b * self.rows).div_ceil(self.blocks.len().max(1))
    }

    /// The largest values over the instants `k ≥ round(share · N)`, the start rounded up to
    /// the next block ([`BLOCKS`]); `share` in `[0, 1]`.
    pub fn after(&self, share: f64) -> After {
        let n = self.rows.saturating_sub(1);
        let k_t = (share.clamp(0.0, 1.0) * n as f64).round() as usize;
        let from = (0..self.blocks.len())
            .find(|&b| self.first(b) >= k_t)
            .unwrap_or(self.blocks.len());
        let mut max = EMPTY;
        for m in &self.blocks[from..] {
            max = Block {
                z: max.z.max(m.z),
                d: max.d.max(m.d),
                v: max.v.max(m.v),
                dw: max.dw.max(m.dw),
            };
        }
        let start = self.first(from);
        After {
            t_start: start as f64 * self.ts,
            samples: self.len.saturating_sub(start),
            max,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row<'a>(k: usize, z: &'a [f64], dhat: [f64; 2], w: f64) -> Row<'a> {
        Row {
            t: k as f64,
            x: &[],
            y: 0.0,
            zm1: 0.0,
            w,
            v: 0.0,
            u: 0.0,
            dhat,
            ztilde: z,
        }
    }

    /// `V = ½(z̃ᵀPz̃ + d̃ᵀΓ⁻¹d̃)` by hand, and the largest values after a transient are those
    /// of the instants after it, whatever the horizon.
    #[test]
    fn values_and_maxima_after_the_transient() {
        let mon = TheoremMonitor::new(&[vec![2.0, 1.0], vec![1.0, 4.0]], [2.0, 0.5], [0.3, 0.1]);
        // z̃ = [1, −1]: z̃ᵀPz̃ = 4; d̃ = [0.2, −0.1].
        let (z, d, v) = mon.values(&[1.0, -1.0], [0.1, 0.2]);
        assert!((v - 0.5 * (4.0 + 0.02 + 0.02)).abs() < 1e-15);
        assert!((z - 2f64.sqrt()).abs() < 1e-15 && (d - 0.05f64.sqrt()).abs() < 1e-15);
        for rows in [1usize, 7, 999, 1000, 1001, 4321] {
            let mut mon = mon.clone();
            mon.start(2, 2, 0.5, rows);
            for k in 0..rows {
                let e = 1.0 / (1.0 + k as f64);
                mon.record(k, &row(k, &[e, 0.0], [0.3, 0.1], k as f64 * 0.25));
            }
            let m = mon.measured();
            let a = m.after(0.5);
            let k_t = (0.5 * (rows - 1) as f64).round() as usize;
            let start = (a.t_start / 0.5).round() as usize;
            assert!(
                start >= k_t && start <= k_t + rows / BLOCKS + 1,
                "{rows}: {start}"
            );
            assert_eq!(a.max.z, 1.0 / (1.0 + start as f64), "{rows}");
            assert_eq!(a.max.d, 0.0);
            if rows > 2 {
                assert_eq!(a.max.dw, 0.25);
            }
            assert_eq!(m.after(0.0).max.z, 1.0);
            assert_eq!(m.len, rows);
        }
    }
}
