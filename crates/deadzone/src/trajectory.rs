//! The record of one closed-loop run: every control instant, column by column.

/// Signals at the control instants `t_k = k T_s`. Row `k` holds `t_k`, `x_k`, the output
/// `y_k = h(x_k)`, `z_m1,k` and the `w_k, v_k, u_k, d̂_k` used during `[t_k, t_{k+1})`, plus
/// `z̃_k`. (What only one controller computes, such as the paper's `σ`, or a diagnostic such
/// as `V(t)`, is recorded by an [`Observer`](crate::sim::Observer) of the run.)
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// Control period `T_s` \[s\].
    pub ts: f64,
    /// `t_k` \[s\].
    pub t: Vec<f64>,
    /// State components `x_i`, one column each.
    pub x: Vec<Vec<f64>>,
    /// The true plant's output `y = h(x)`.
    pub y: Vec<f64>,
    /// Reference-model output `z_m1`.
    pub zm1: Vec<f64>,
    /// Linearizing command `w`.
    pub w: Vec<f64>,
    /// Actuator command `v`.
    pub v: Vec<f64>,
    /// Plant input `u`.
    pub u: Vec<f64>,
    /// Width estimates `[d̂₊, d̂₋]`.
    pub dhat: [Vec<f64>; 2],
    /// Tracking error in normal-form coordinates `z̃ = ξ − z_m`, one column per component.
    pub ztilde: Vec<Vec<f64>>,
}

/// One row of a [`Trajectory`]: the signals at a control instant `t_k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row<'a> {
    /// `t_k` \[s\].
    pub t: f64,
    /// `x_k`.
    pub x: &'a [f64],
    /// `y_k = h(x_k)`.
    pub y: f64,
    /// `z_m1,k`.
    pub zm1: f64,
    /// The command before compensation `w_k`.
    pub w: f64,
    /// The actuator command `v_k`.
    pub v: f64,
    /// The plant input `u_k`.
    pub u: f64,
    /// The width estimates `d̂_k` used.
    pub dhat: [f64; 2],
    /// `z̃_k = ξ_k − z_m,k`.
    pub ztilde: &'a [f64],
}

impl Trajectory {
    /// An empty record for `n` states and relative degree `rho`, with room for `rows`.
    pub fn with_capacity(n: usize, rho: usize, ts: f64, rows: usize) -> Self {
        let col = || Vec::with_capacity(rows);
        Self {
            ts,
            t: col(),
            x: (0..n).map(|_| col()).collect(),
            y: col(),
            zm1: col(),
            w: col(),
            v: col(),
            u: col(),
            dhat: [col(), col()],
            ztilde: (0..rho).map(|_| col()).collect(),
        }
    }

    /// This record emptied for `n` states and relative degree `rho`, with room for `rows`;
    /// the memory it already has is kept.
    pub fn reset(mut self, n: usize, rho: usize, ts: f64, rows: usize) -> Self {
        self.ts = ts;
        self.x.resize_with(n, Vec::new);
        self.ztilde.resize_with(rho, Vec::new);
        let [d0, d1] = &mut self.dhat;
        let columns = [
            &mut self.t,
            &mut self.y,
            &mut self.zm1,
            &mut self.w,
            &mut self.v,
            &mut self.u,
            d0,
            d1,
        ];
        for c in columns
            .into_iter()
            .chain(self.x.iter_mut())
            .chain(self.ztilde.iter_mut())
        {
            c.clear();
            c.reserve(rows);
        }
        self
    }

    /// Appends a row (a row's `x` and `z̃` fill the columns there are, as many as the
    /// shorter of the two has).
    #[inline(always)]
    pub fn push(&mut self, row: &Row<'_>) {
        self.t.push(row.t);
        for (c, &xi) in self.x.iter_mut().zip(row.x) {
            c.push(xi);
        }
        self.y.push(row.y);
        self.zm1.push(row.zm1);
        self.w.push(row.w);
        self.v.push(row.v);
        self.u.push(row.u);
        self.dhat[0].push(row.dhat[0]);
        self.dhat[1].push(row.dhat[1]);
        for (c, &z) in self.ztilde.iter_mut().zip(row.ztilde) {
            c.push(z);
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The output tracking error `e_k = y_k − z_m1,k`, with `y = h(x)` (eq. (32)'s `e`).
    pub fn error(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.y.iter().zip(&self.zm1).map(|(y, z)| y - z)
    }
}
