//! The record of one closed-loop run: every control instant, column by column.

/// Signals at the control instants `t_k = k T_s`. Row `k` holds `t_k`, `x_k`, the output
/// `y_k = h(x_k)`, `z_m1,k` and the `w_k, v_k, u_k, d̂_k` used during `[t_k, t_{k+1})`, plus
/// `z̃_k`, `σ_k` and `V(t_k)`.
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
    /// `σ = z̃ᵀPb`.
    pub sigma: Vec<f64>,
    /// `V = ½(z̃ᵀPz̃ + d̃ᵀΓ⁻¹d̃)`.
    pub lyapunov: Vec<f64>,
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
            sigma: col(),
            lyapunov: col(),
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
            &mut self.sigma,
            &mut self.lyapunov,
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

    /// Appends row `k`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        t: f64,
        x: &[f64],
        y: f64,
        zm1: f64,
        step: &deadzone_core::Step<f64>,
        u: f64,
        ztilde: &[f64],
        lyapunov: f64,
    ) {
        self.t.push(t);
        for (c, &xi) in self.x.iter_mut().zip(x) {
            c.push(xi);
        }
        self.y.push(y);
        self.zm1.push(zm1);
        self.w.push(step.w);
        self.v.push(step.v);
        self.u.push(u);
        self.dhat[0].push(step.dhat[0]);
        self.dhat[1].push(step.dhat[1]);
        for (c, &z) in self.ztilde.iter_mut().zip(ztilde) {
            c.push(z);
        }
        self.sigma.push(step.sigma);
        self.lyapunov.push(lyapunov);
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
