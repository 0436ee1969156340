//! What watches a run without changing it: [`Observer`] (the Lyapunov function of the
//! stability test, a progress bar), [`Progress`] for a progress callback, and [`Cancel`],
//! a flag that stops a run from another thread (Ctrl-C in the Python package).

use std::sync::atomic::{AtomicBool, Ordering};

/// What an [`Observer`] sees at the control instant `t_k`, after the controller's step and
/// the actuator, before the plant is integrated over `[t_k, t_{k+1}]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instant<'a, O, const N: usize, const R: usize> {
    /// The control step `k`.
    pub k: usize,
    /// `t_k` \[s\].
    pub t: f64,
    /// The plant state `x_k`.
    pub x: &'a [f64; N],
    /// `ξ_k = T(x_k)`.
    pub xi: &'a [f64; R],
    /// The reference-model state `z_m,k`.
    pub zm: &'a [f64; R],
    /// The tracking error `z̃_k = ξ_k − z_m,k`.
    pub ztilde: &'a [f64; R],
    /// What the controller returned (for the paper's controller its
    /// [`Step`](deadzone_core::Step): `σ`, `X(w)`, `d̂_k`, …).
    pub output: &'a O,
    /// The plant input `u_k` \[units of the plant input\].
    pub u: f64,
}

/// Watches a run: every control instant, and progress. Every method does nothing by
/// default; `()` is the observer that watches nothing (the builder's default), `&mut O`
/// lends one (read it after the run), and a pair `(A, B)` gives both the same calls.
///
/// It runs inside the hot loop: an observer that records should reserve its memory in
/// [`start`](Self::start), so that the loop still allocates nothing.
pub trait Observer<O, const N: usize, const R: usize> {
    /// Before the first step: the run will record at most `rows` control instants.
    #[inline(always)]
    fn start(&mut self, rows: usize) {
        let _ = rows;
    }

    /// At every recorded control instant.
    #[inline(always)]
    fn instant(&mut self, instant: &Instant<'_, O, N, R>) {
        let _ = instant;
    }

    /// `steps` control periods were done since the last call: about every
    /// [`PROGRESS_EVERY`](super::PROGRESS_EVERY) steps, and once when the run ends or stops
    /// (the calls add up to the periods done).
    #[inline(always)]
    fn progress(&mut self, steps: u64) {
        let _ = steps;
    }

    /// Whether the run is to stop now, asked right after each
    /// [`progress`](Self::progress) report of [`PROGRESS_EVERY`](super::PROGRESS_EVERY)
    /// steps. A run told so stops with [`Failure::Cancelled`](super::Failure::Cancelled),
    /// keeping the rows recorded until then. Never, by default.
    #[inline(always)]
    fn cancelled(&self) -> bool {
        false
    }
}

impl<O, const N: usize, const R: usize> Observer<O, N, R> for () {}

impl<O, Ob: Observer<O, N, R> + ?Sized, const N: usize, const R: usize> Observer<O, N, R>
    for &mut Ob
{
    #[inline(always)]
    fn start(&mut self, rows: usize) {
        (**self).start(rows)
    }
    #[inline(always)]
    fn instant(&mut self, instant: &Instant<'_, O, N, R>) {
        (**self).instant(instant)
    }
    #[inline(always)]
    fn progress(&mut self, steps: u64) {
        (**self).progress(steps)
    }
    #[inline(always)]
    fn cancelled(&self) -> bool {
        (**self).cancelled()
    }
}

impl<O, A, B, const N: usize, const R: usize> Observer<O, N, R> for (A, B)
where
    A: Observer<O, N, R>,
    B: Observer<O, N, R>,
{
    #[inline(always)]
    fn start(&mut self, rows: usize) {
        self.0.start(rows);
        self.1.start(rows);
    }
    #[inline(always)]
    fn instant(&mut self, instant: &Instant<'_, O, N, R>) {
        self.0.instant(instant);
        self.1.instant(instant);
    }
    #[inline(always)]
    fn progress(&mut self, steps: u64) {
        self.0.progress(steps);
        self.1.progress(steps);
    }
    #[inline(always)]
    fn cancelled(&self) -> bool {
        self.0.cancelled() || self.1.cancelled()
    }
}

/// An observer of progress only: calls `F` with the control steps done, as
/// [`Observer::progress`] says (a progress bar).
#[derive(Debug, Clone, Copy)]
pub struct Progress<F>(pub F);

impl<O, F: FnMut(u64), const N: usize, const R: usize> Observer<O, N, R> for Progress<F> {
    #[inline(always)]
    fn progress(&mut self, steps: u64) {
        (self.0)(steps)
    }
}

/// An observer that stops the run once its flag is set (from any thread): the
/// [`Observer::cancelled`] hook. Pair it with another observer, `(Progress(f), Cancel(&flag))`.
///
/// ```
/// use std::sync::atomic::AtomicBool;
/// use deadzone::sim::{Cancel, Observer};
/// let flag = AtomicBool::new(false);
/// let watch = Cancel(&flag);
/// assert!(!<Cancel<'_> as Observer<(), 1, 1>>::cancelled(&watch));
/// flag.store(true, std::sync::atomic::Ordering::Relaxed);
/// assert!(<Cancel<'_> as Observer<(), 1, 1>>::cancelled(&watch));
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Cancel<'a>(pub &'a AtomicBool);

impl<O, const N: usize, const R: usize> Observer<O, N, R> for Cancel<'_> {
    #[inline(always)]
    fn cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}
