//! The reference model's trajectory, computed once for the runs that share it.
//!
//! The reference model (32) sees only `r_d(t)`: its trajectory `z_m(t_k)` is the same in
//! every run with the same gains `F`, reference, `z_m(0)`, `T_s` and sub-steps, whatever the
//! plant, the deadzone or the controller. The runs of a Monte Carlo study share it by the
//! thousand. A [`ReferenceTape`] keeps `z_m(t_k)` and `r_d(t_k)` for `k = 0..=N`, computed by
//! the simulator's own step (`advance`, which the loop calls too), so a run that reads it
//! ([`SimBuilder::tape`](super::SimBuilder::tape)) computes the bits of a run that
//! integrates the model itself; it only skips the model's RK4 and the sines of `r_d`, about a
//! fifth of the arm's step. [`Tapes`] hands tapes out within a study: one for each
//! trajectory that at least two of its runs share, within a memory budget, dropped after its
//! last run.

use std::any::Any;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use deadzone_core::ReferenceModel;

use super::reference::LastValue;
use super::{Reference, SimConfig, Sine, PROGRESS_EVERY};

/// `z_m(t_{k+1})` from `z_m(t_k)`: `substeps` RK4 steps of the reference model (32) over
/// `[t, t + substeps·h]`, `h = T_s/substeps` \[s\], `r_d` sampled at the stage times (step 8
/// of the loop, docs/scenario.md). The simulator and [`ReferenceTape::new`] both call this.
#[inline(always)]
pub(super) fn advance<Rf: Reference, const R: usize>(
    model: &ReferenceModel<f64, R>,
    r_d: &LastValue<'_, Rf>,
    mut zm: [f64; R],
    t: f64,
    h: f64,
    substeps: usize,
) -> [f64; R] {
    for j in 0..substeps {
        let tj = t + j as f64 * h;
        zm = model.rk4_step(&zm, tj, h, |t| r_d.at(t));
    }
    zm
}

/// The trajectory of a reference model (32) at the control instants `t_k = k T_s`,
/// `k = 0..=N`: `z_m(t_k)` and `r_d(t_k)`, as the simulator computes them.
///
/// ```
/// use deadzone::core::ReferenceModel;
/// use deadzone::sim::{ReferenceTape, SimConfig, Sine};
/// let model = ReferenceModel::new([2.0, 3.0]).unwrap();
/// let sine = Sine { amp: 2.0, omega: 1.0, bias: 0.0 };
/// let config = SimConfig { steps: 1_000, ..SimConfig::default() };
/// let tape = ReferenceTape::new(model, sine, [0.0; 2], &config);
/// assert_eq!(tape.len(), 1_001);
/// assert_eq!(tape.r_d(10), 2.0 * (10.0 * 1e-3f64).sin());
/// ```
#[derive(Debug, Clone)]
pub struct ReferenceTape<Rf, const R: usize> {
    model: ReferenceModel<f64, R>,
    reference: Rf,
    ts: f64,
    substeps: usize,
    zm: Vec<[f64; R]>,
    r_d: Vec<f64>,
}

impl<Rf: Reference, const R: usize> ReferenceTape<Rf, R> {
    /// The trajectory of `model` driven by `reference` from `zm0` over `config.steps`
    /// control periods of `config.ts` with `config.substeps` RK4 steps each (its other
    /// settings do not concern the model). Nothing is checked: a non-finite `z_m` is kept as
    /// it comes, and the run that reads it stops there as it would have.
    pub fn new(
        model: ReferenceModel<f64, R>,
        reference: Rf,
        zm0: [f64; R],
        config: &SimConfig,
    ) -> Self {
        let never = AtomicBool::new(false);
        let tape = Self::new_cancellable(model, reference, zm0, config, &never);
        tape.expect("never cancelled")
    }

    /// As [`new`](Self::new), given up (`None`) when `cancel` is set: it is looked at every
    /// [`PROGRESS_EVERY`] control periods, as a run does.
    pub fn new_cancellable(
        model: ReferenceModel<f64, R>,
        reference: Rf,
        zm0: [f64; R],
        config: &SimConfig,
        cancel: &AtomicBool,
    ) -> Option<Self> {
        let (ts, steps) = (config.ts, config.steps);
        let (substeps, h) = config.rk4_steps();
        let mut zm = Vec::with_capacity(steps + 1);
        let mut r = Vec::with_capacity(steps + 1);
        {
            let r_d = LastValue::new(&reference);
            let mut z = zm0;
            for k in 0..=steps {
                let t = k as f64 * ts;
                zm.push(z);
                r.push(r_d.at(t));
                if k < steps {
                    z = advance(&model, &r_d, z, t, h, substeps);
                }
                if k % PROGRESS_EVERY == 0 && cancel.load(Ordering::Relaxed) {
                    return None;
                }
            }
        }
        Some(Self {
            model,
            reference,
            ts,
            substeps,
            zm,
            r_d: r,
        })
    }
}

impl<Rf, const R: usize> ReferenceTape<Rf, R> {
    /// The number of control instants it holds, `N + 1`.
    pub fn len(&self) -> usize {
        self.r_d.len()
    }

    /// Whether it holds no instant (never: a tape holds at least `t_0`).
    pub fn is_empty(&self) -> bool {
        self.r_d.is_empty()
    }

    /// `z_m(t_k)`.
    #[inline(always)]
    pub fn zm(&self, k: usize) -> [f64; R] {
        self.zm[k]
    }

    /// `r_d(t_k)`.
    #[inline(always)]
    pub fn r_d(&self, k: usize) -> f64 {
        self.r_d[k]
    }

    /// Whether it was computed for `reference` (checked when a simulation takes it:
    /// [`SimBuilder::tape`](super::SimBuilder::tape)).
    pub fn is_for(&self, reference: &Rf) -> bool
    where
        Rf: PartialEq,
    {
        self.reference == *reference
    }

    /// Why this tape is not the trajectory of a run of `model` from `zm0` under `config`
    /// (the part that differs), or `Ok` when it is: gains, `z_m(0)`, `T_s` and sub-steps
    /// equal bit for bit, and at least `config.steps + 1` instants (a longer tape's first
    /// instants are those of a shorter run). The reference is [`is_for`](Self::is_for)'s.
    pub fn check(
        &self,
        model: &ReferenceModel<f64, R>,
        zm0: &[f64; R],
        config: &SimConfig,
    ) -> Result<(), &'static str> {
        if bits(self.model.gains()) != bits(model.gains()) {
            Err("it was computed for other gains F")
        } else if bits(&self.zm[0]) != bits(zm0) {
            Err("it was computed from another zm0")
        } else if self.ts.to_bits() != config.ts.to_bits() {
            Err("it was computed for another ts")
        } else if self.substeps != config.rk4_steps().0 {
            Err("it was computed for another number of substeps")
        } else if self.len() <= config.steps {
            Err("it is shorter than the run")
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
impl<Rf: Clone, const R: usize> ReferenceTape<Rf, R> {
    /// This tape with `z_m,0(t_k)` (`zm`) or `r_d(t_k)` (not `zm`) one ulp larger: a tape
    /// that a run reading it must show.
    pub(crate) fn nudged(&self, k: usize, zm: bool) -> Self {
        let mut t = self.clone();
        if zm {
            t.zm[k][0] = t.zm[k][0].next_up();
        } else {
            t.r_d[k] = t.r_d[k].next_up();
        }
        t
    }
}

fn bits<const R: usize>(v: &[f64; R]) -> [u64; R] {
    v.map(f64::to_bits)
}

/// What identifies a reference model's trajectory: the bits of its gains, `z_m(0)`, the
/// sine's amplitude, frequency and bias, `T_s`, and the sub-steps and steps.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct TapeKey {
    gains: Vec<u64>,
    zm0: Vec<u64>,
    sine: [u64; 3],
    ts: u64,
    substeps: usize,
    steps: usize,
}

impl TapeKey {
    /// The key of the trajectory from `zm0` of the model with gains `gains` driven by
    /// `sine`, under `config`.
    pub fn new(gains: &[f64], zm0: &[f64], sine: &Sine, config: &SimConfig) -> Self {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect();
        Self {
            gains: bits(gains),
            zm0: bits(zm0),
            sine: [sine.amp, sine.omega, sine.bias].map(f64::to_bits),
            ts: config.ts.to_bits(),
            substeps: config.rk4_steps().0,
            steps: config.steps,
        }
    }

    /// The bytes of its tape.
    fn bytes(&self) -> usize {
        (self.steps + 1).saturating_mul((self.gains.len() + 1) * 8)
    }
}

/// The [`ReferenceTape`]s of a study's runs (driven by a [`Sine`], as scenarios are).
///
/// Planned from the keys of the runs that will run ([`plan`](Self::plan)), it keeps a slot
/// for each trajectory that two or more of them share. Every planned run
/// [`claim`](Self::claim)s its slot once, before anything in it can fail; the first run that
/// asks for the tape ([`Claim::tape`]) makes it, and the slot is closed when its last run
/// has claimed it, so the tape is dropped when the last run reading it ends. The tapes alive
/// at once take at most [`BUDGET`](Self::BUDGET) bytes (a trajectory beyond it is
/// integrated by each of its runs), plus those still read by the runs under way.
#[derive(Debug, Default)]
pub struct Tapes {
    inner: Mutex<Inner>,
    made: AtomicUsize,
}

#[derive(Debug, Default)]
struct Inner {
    slots: BTreeMap<TapeKey, Slot>,
    live: usize,
    budget: usize,
}

/// A tape's cell: empty until made; `None` when its maker was cancelled.
type Shared = Arc<OnceLock<Option<Arc<dyn Any + Send + Sync>>>>;

#[derive(Debug)]
struct Slot {
    /// The runs that have not claimed it yet.
    users_left: usize,
    /// `None` until the first claim; then the tape's cell, or `None` when over the budget.
    tape: Option<Option<Shared>>,
}

impl Tapes {
    /// The most bytes of tapes kept at once: 256 MiB (the arm's 72 s case takes 2.9 MB).
    pub const BUDGET: usize = 256 << 20;

    /// No tapes: every run integrates its model itself.
    pub const fn none() -> Self {
        Self {
            inner: Mutex::new(Inner {
                slots: BTreeMap::new(),
                live: 0,
                budget: 0,
            }),
            made: AtomicUsize::new(0),
        }
    }

    /// The tapes of runs with these keys (one a run): a slot for each key that occurs at
    /// least twice.
    pub fn plan(keys: impl IntoIterator<Item = TapeKey>) -> Self {
        let mut counts = BTreeMap::<TapeKey, usize>::new();
        for k in keys {
            *counts.entry(k).or_default() += 1;
        }
        let slots = counts
            .into_iter()
            .filter(|&(_, n)| n >= 2)
            .map(|(k, n)| {
                let slot = Slot {
                    users_left: n,
                    tape: None,
                };
                (k, slot)
            })
            .collect();
        Self {
            inner: Mutex::new(Inner {
                slots,
                live: 0,
                budget: Self::BUDGET,
            }),
            made: AtomicUsize::new(0),
        }
    }

    /// The same plan with at most `bytes` of tapes alive at once instead of
    /// [`BUDGET`](Self::BUDGET).
    pub fn with_budget(self, bytes: usize) -> Self {
        let mut inner = self.inner.into_inner().unwrap_or_else(|e| e.into_inner());
        inner.budget = bytes;
        Self {
            inner: Mutex::new(inner),
            made: self.made,
        }
    }

    /// One planned run's claim on the tape of `key`: empty when the key was not planned (no
    /// other run shares it), all its runs have claimed it already, or its tape would exceed
    /// the budget (decided at its first claim).
    pub fn claim(&self, key: &TapeKey) -> Claim<'_> {
        let mut inner = self.inner.lock().unwrap_or_else(|e| e.into_inner());
        let Inner {
            slots,
            live,
            budget,
        } = &mut *inner;
        let Some(slot) = slots.get_mut(key) else {
            return Claim(None);
        };
        let bytes = key.bytes();
        let cell = slot
            .tape
            .get_or_insert_with(|| {
                let total = live.checked_add(bytes).filter(|&b| b <= *budget)?;
                *live = total;
                Some(Shared::default())
            })
            .clone();
        slot.users_left -= 1;
        if slot.users_left == 0 {
            slots.remove(key);
            if cell.is_some() {
                *live -= bytes;
            }
        }
        Claim(cell.map(|c| (c, &self.made)))
    }

    /// [`claim`](Self::claim) and [`Claim::tape`] at once, never cancelled (the tests'
    /// shorthand; a run claims first and asks later, [`run::execute`](crate::run::execute)).
    #[cfg(test)]
    fn get<const R: usize>(
        &self,
        model: &ReferenceModel<f64, R>,
        sine: &Sine,
        zm0: &[f64; R],
        config: &SimConfig,
    ) -> Option<Arc<ReferenceTape<Sine, R>>> {
        let key = TapeKey::new(model.gains(), zm0, sine, config);
        let never = AtomicBool::new(false);
        self.claim(&key).tape(model, sine, zm0, config, &never)
    }

    /// How many tapes were made.
    pub fn made(&self) -> usize {
        self.made.load(Ordering::Relaxed)
    }

    /// The bytes of the tapes of open slots (made, or to be made by their next run).
    pub fn live_bytes(&self) -> usize {
        self.inner.lock().unwrap_or_else(|e| e.into_inner()).live
    }
}

/// A run's claim on a shared tape ([`Tapes::claim`]).
#[derive(Debug)]
pub struct Claim<'a>(Option<(Shared, &'a AtomicUsize)>);

impl Claim<'_> {
    /// The claimed tape, made now if no other run has made it: the trajectory of `model`
    /// driven by `sine` from `zm0` under `config`, which must be those of the claimed key
    /// (the simulator checks it: [`SimBuilder::tape`](super::SimBuilder::tape)). `None` when
    /// there is none, or when its making was cancelled (`cancel`; the runs that waited for
    /// it integrate their model themselves, and stop as cancelled runs do).
    pub fn tape<const R: usize>(
        &self,
        model: &ReferenceModel<f64, R>,
        sine: &Sine,
        zm0: &[f64; R],
        config: &SimConfig,
        cancel: &AtomicBool,
    ) -> Option<Arc<ReferenceTape<Sine, R>>> {
        let (cell, made) = self.0.as_ref()?;
        let tape = cell.get_or_init(|| {
            let tape = ReferenceTape::new_cancellable(*model, *sine, *zm0, config, cancel)?;
            made.fetch_add(1, Ordering::Relaxed);
            Some(Arc::new(tape) as Arc<dyn Any + Send + Sync>)
        });
        Arc::clone(tape.as_ref()?).downcast().ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> ReferenceModel<f64, 3> {
        ReferenceModel::new([6.0, 11.0, 6.0]).unwrap()
    }

    const SINE: Sine = Sine {
        amp: 6.0,
        omega: 2.0,
        bias: 0.5,
    };

    fn config(steps: usize, substeps: usize) -> SimConfig {
        SimConfig {
            steps,
            substeps,
            ..SimConfig::default()
        }
    }

    /// The tape is the model integrated step by step as the loop does, written out here
    /// independently (one RK4 step of the whole stacked form each sub-step).
    #[test]
    fn the_tape_is_the_model_integrated() {
        for substeps in [1, 3] {
            let c = config(500, substeps);
            let tape = ReferenceTape::new(model(), SINE, [0.1, -0.2, 0.3], &c);
            let h = c.ts / substeps as f64;
            let mut z = [0.1, -0.2, 0.3];
            for k in 0..=c.steps {
                let t = k as f64 * c.ts;
                assert_eq!(bits(&tape.zm(k)), bits(&z), "k = {k}");
                assert_eq!(tape.r_d(k).to_bits(), SINE.r_d(t).to_bits());
                for j in 0..substeps {
                    let tj = t + j as f64 * h;
                    z = model().rk4_step(&z, tj, h, |t| SINE.r_d(t));
                }
            }
            assert_eq!(tape.len(), 501);
        }
    }

    #[test]
    fn check_names_what_differs() {
        let (c, zm0) = (config(100, 1), [0.1, 0.0, 0.0]);
        let tape = ReferenceTape::new(model(), SINE, zm0, &c);
        assert_eq!(tape.check(&model(), &zm0, &c), Ok(()));
        assert_eq!(tape.check(&model(), &zm0, &config(50, 1)), Ok(()));
        assert!(tape.is_for(&SINE));
        assert!(!tape.is_for(&Sine { bias: 0.0, ..SINE }));
        let other = ReferenceModel::new([6.0, 11.0, 6.5]).unwrap();
        let e = |r: Result<(), &str>| r.unwrap_err().to_string();
        assert!(e(tape.check(&other, &zm0, &c)).contains("gains"));
        assert!(e(tape.check(&model(), &[0.0; 3], &c)).contains("zm0"));
        assert!(e(tape.check(&model(), &[0.1, -0.0, 0.0], &c)).contains("zm0"));
        assert!(e(tape.check(&model(), &zm0, &config(100, 2))).contains("substeps"));
        let ts = SimConfig { ts: 2e-3, ..c };
        assert!(e(tape.check(&model(), &zm0, &ts)).contains("ts"));
        assert!(e(tape.check(&model(), &zm0, &config(101, 1))).contains("shorter"));
    }

    #[test]
    fn a_tape_is_shared_by_its_runs_and_dropped_after_the_last() {
        let (c, zm0) = (config(1000, 1), [0.0; 3]);
        let key = |zm0: &[f64; 3]| TapeKey::new(model().gains(), zm0, &SINE, &c);
        let alone = [0.5, 0.0, 0.0];
        let tapes = Tapes::plan([key(&zm0), key(&alone), key(&zm0), key(&zm0)]);
        assert!(
            tapes.get(&model(), &SINE, &alone, &c).is_none(),
            "not shared"
        );
        let first = tapes.get(&model(), &SINE, &zm0, &c).unwrap();
        assert_eq!(tapes.live_bytes(), 1001 * 4 * 8);
        let second = tapes.get(&model(), &SINE, &zm0, &c).unwrap();
        assert!(Arc::ptr_eq(&first, &second), "computed once");
        let last = tapes.get(&model(), &SINE, &zm0, &c).unwrap();
        assert!(Arc::ptr_eq(&first, &last));
        assert_eq!(tapes.live_bytes(), 0, "dropped after the last run asked");
        assert_eq!(tapes.made(), 1);
        assert!(
            tapes.get(&model(), &SINE, &zm0, &c).is_none(),
            "no run left"
        );
        assert!(Tapes::none().get(&model(), &SINE, &zm0, &c).is_none());
    }

    /// A run that claims its tape and fails before asking for it (or is cancelled) still
    /// closes the slot: the next run makes the tape, and it is dropped after the last claim.
    #[test]
    fn a_claim_never_used_still_counts() {
        let (c, zm0) = (config(100, 1), [0.0; 3]);
        let key = TapeKey::new(model().gains(), &zm0, &SINE, &c);
        let tapes = Tapes::plan([key.clone(), key.clone(), key.clone()]);
        drop(tapes.claim(&key));
        assert!(tapes.get(&model(), &SINE, &zm0, &c).is_some());
        assert_eq!(tapes.made(), 1);
        assert_ne!(tapes.live_bytes(), 0);
        drop(tapes.claim(&key));
        assert_eq!(tapes.live_bytes(), 0, "closed by its last claim");
        let (never, none) = (AtomicBool::new(false), Tapes::none());
        let unplanned = none.claim(&key);
        assert!(unplanned.tape(&model(), &SINE, &zm0, &c, &never).is_none());
    }

    /// A tape whose making is cancelled is none, for its maker and for the runs after it.
    #[test]
    fn a_cancelled_tape_is_none() {
        let (c, zm0) = (config(100_000, 1), [0.0; 3]);
        let key = TapeKey::new(model().gains(), &zm0, &SINE, &c);
        let tapes = Tapes::plan([key.clone(), key.clone()]);
        let cancel = AtomicBool::new(true);
        let first = tapes.claim(&key);
        assert!(first.tape(&model(), &SINE, &zm0, &c, &cancel).is_none());
        let never = AtomicBool::new(false);
        assert!(tapes
            .claim(&key)
            .tape(&model(), &SINE, &zm0, &c, &never)
            .is_none());
        assert_eq!(tapes.made(), 0);
        assert!(ReferenceTape::new_cancellable(model(), SINE, zm0, &c, &cancel).is_none());
    }

    #[test]
    fn tapes_stay_within_the_budget() {
        // Two shared trajectories of 32 kB each (R = 3, 4 numbers an instant) in a budget of
        // 48 kB: the second is over it while the first is alive, so its runs integrate the
        // model. That is decided at its first claim: it stays so after the first is dropped.
        let c = config(999, 1);
        let key = |zm0: &[f64; 3]| TapeKey::new(model().gains(), zm0, &SINE, &c);
        let (a, b) = ([0.0; 3], [1.0, 0.0, 0.0]);
        let keys = [key(&a), key(&a), key(&b), key(&b), key(&b)];
        assert_eq!(key(&a).bytes(), 32_000);
        let tapes = Tapes::plan(keys).with_budget(48_000);
        assert!(tapes.get(&model(), &SINE, &a, &c).is_some());
        assert!(
            tapes.get(&model(), &SINE, &b, &c).is_none(),
            "over the budget"
        );
        assert!(tapes.get(&model(), &SINE, &a, &c).is_some());
        assert_eq!(tapes.live_bytes(), 0);
        assert!(
            tapes.get(&model(), &SINE, &b, &c).is_none(),
            "decided by its first run"
        );
        assert!(tapes.get(&model(), &SINE, &b, &c).is_none());
    }
}
