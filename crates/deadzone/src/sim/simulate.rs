//! The closed loop itself: [`Simulation`] and its [`run`](Simulation::run).

use deadzone_core::{rk4::rk4_step, ReferenceModel};

use super::reference::LastValue;
use super::tape::advance;
use super::{
    Actuator, Component, ControlLaw, Failure, Instant, Observer, Output, Recorder, Reference,
    ReferenceTape, Sample, SimConfig, SimError, PROGRESS_EVERY,
};
use crate::plant::{ControlAffine, Linearization};
use crate::trajectory::{Row, Trajectory};

/// A checked closed loop, ready to run: made by [`Simulation::builder`] and
/// [`SimBuilder::build`](super::SimBuilder::build).
#[derive(Debug, Clone)]
pub struct Simulation<'a, P, L, C, Rf, A, Ob, const N: usize, const R: usize> {
    pub(super) plant: &'a P,
    pub(super) linearization: &'a L,
    pub(super) controller: C,
    pub(super) model: ReferenceModel<f64, R>,
    pub(super) reference: Rf,
    pub(super) actuator: A,
    pub(super) observer: Ob,
    pub(super) x0: [f64; N],
    pub(super) zm0: [f64; R],
    pub(super) config: SimConfig,
    /// The reference model's trajectory, when read instead of integrated.
    pub(super) tape: Option<&'a ReferenceTape<Rf, R>>,
}

impl<P, L, C, Rf, A, Ob, const N: usize, const R: usize> Simulation<'_, P, L, C, Rf, A, Ob, N, R>
where
    P: ControlAffine<N>,
    L: Linearization<N, R>,
    C: ControlLaw<N, R>,
    Rf: Reference,
    A: Actuator<C::Output>,
    Ob: Observer<C::Output, N, R>,
{
    /// Runs the closed loop over `config.steps` control periods from `x0`, `zm0` and the
    /// controller's [`reset`](ControlLaw::reset) state, and records every control instant.
    /// A run stops early, with what it recorded, when the controller fails, a state leaves
    /// `±state_bound` or is not finite, or `α` changes sign or becomes small
    /// ([`Failure`]).
    pub fn run(&mut self) -> Result<Trajectory, SimError<C::Error>> {
        self.run_into(Trajectory::default())
    }

    /// As [`run`](Self::run), recording into `recorder` ([`Recorder::start`] resets it
    /// first): a [`Trajectory`] keeps every row, [`OnlineMetrics`](crate::metrics::OnlineMetrics)
    /// only the metrics, a [`Recording`](crate::recording::Recording) a bounded record (see
    /// [`super::record`]). A recorder kept from an earlier run of the same length is reused
    /// without allocating or touching fresh memory, which is what studies of many runs do.
    /// A run that stops early returns the recorder, with the rows before the stop and
    /// [`finish`](Recorder::finish)ed, in [`SimError::partial`].
    pub fn run_into<Rec: Recorder>(
        &mut self,
        mut recorder: Rec,
    ) -> Result<Rec, SimError<C::Error, Rec>> {
        let Self {
            plant,
            linearization,
            controller,
            model,
            reference,
            actuator,
            observer,
            x0,
            zm0,
            config,
            tape,
        } = self;
        let (plant, linearization, model, config) = (*plant, *linearization, *model, *config);
        let tape = *tape;
        controller.reset();
        let ts = config.ts;
        let (substeps, h) = config.rk4_steps();
        let rows = config.steps + 1;
        // The plant's own states: the first n of the N the loop integrates (ControlAffine::n).
        let n = plant.n();
        recorder.start(n, R, ts, rows);
        let mut traj = recorder;
        observer.start(rows);
        let mut x = *x0;
        let mut zm = *zm0;
        let mut since_report = 0usize;
        // r_d is evaluated once per distinct time: the measurement at t_k is RK4's first stage,
        // the two mid stages share t + h/2, and the last stage is usually bit-equal to t_{k+1}.
        // With a tape, z_m and r_d(t_k) are read from it: the same bits (`advance` made it).
        let r_d = LastValue::new(&*reference);
        // α's sign and size at x_0: the guard against a singular linearizing law along the run.
        // (An unusable α(x_0) disarms it; the controller then refuses the first step itself.)
        let alpha0 = linearization.normal_form(&x).alpha;
        let limit = state_limit(config.state_bound);
        let (alpha_sign, alpha_floor) = if alpha0.is_finite() && alpha0 != 0.0 {
            (alpha0.signum(), config.alpha_ratio_min * alpha0.abs())
        } else {
            (1.0, f64::NEG_INFINITY)
        };
        for k in 0..=config.steps {
            let t = k as f64 * ts;
            let nf = linearization.normal_form(&x);
            // One comparison covers both: a sign change makes the product negative. A NaN α
            // fails it too and is left to the controller, which names it.
            if nf.alpha * alpha_sign <= alpha_floor && nf.alpha.is_finite() {
                let failure = alpha_failure(nf.alpha, alpha0, config.alpha_ratio_min);
                observer.progress(since_report as u64);
                return Err(fail(traj, k, t, &x[..n], failure));
            }
            let sample = Sample {
                k,
                t,
                ts,
                x: &x,
                xi: nf.xi,
                zm,
                alpha: nf.alpha,
                beta: nf.beta,
                r_d: match tape {
                    Some(tape) => tape.r_d(k),
                    None => r_d.at(t),
                },
            };
            let out = match controller.step(&sample) {
                Ok(out) => out,
                Err(e) => {
                    observer.progress(since_report as u64);
                    return Err(fail(traj, k, t, &x[..n], Failure::Controller(e)));
                }
            };
            let v = out.v();
            let u = actuator.apply(v, &out);
            let ztilde: [f64; R] = core::array::from_fn(|i| nf.xi[i] - zm[i]);
            traj.record(
                k,
                &Row {
                    t,
                    x: &x[..n],
                    y: plant.h(&x),
                    zm1: zm[0],
                    w: out.w(),
                    v,
                    u,
                    dhat: out.dhat(),
                    ztilde: &ztilde,
                },
            );
            observer.instant(&Instant {
                k,
                t,
                x: &x,
                xi: &nf.xi,
                zm: &zm,
                ztilde: &ztilde,
                output: &out,
                u,
            });
            if k == config.steps {
                break;
            }
            // 8. hold u over [t_k, t_{k+1}] (the plant and the model are decoupled)
            for j in 0..substeps {
                let tj = t + j as f64 * h;
                x = rk4_step(|_, x| plant.dynamics(x, u), tj, &x, h);
            }
            zm = match tape {
                Some(tape) => tape.zm(k + 1),
                None => advance(&model, &r_d, zm, t, h, substeps),
            };
            if !(within(&x, limit) & within(&zm, limit)) {
                if let Some(failure) = check(&x, Component::State, config.state_bound)
                    .or_else(|| check(&zm, Component::Model, config.state_bound))
                {
                    let t1 = (k + 1) as f64 * ts;
                    observer.progress(since_report as u64);
                    return Err(fail(traj, k + 1, t1, &x[..n], failure));
                }
            }
            since_report += 1;
            if since_report == PROGRESS_EVERY {
                observer.progress(since_report as u64);
                since_report = 0;
                if observer.cancelled() {
                    let t1 = (k + 1) as f64 * ts;
                    return Err(fail(traj, k + 1, t1, &x[..n], Failure::Cancelled));
                }
            }
        }
        observer.progress(since_report as u64);
        traj.finish();
        Ok(traj)
    }
}

impl<P, L, C, Rf, A, Ob, const N: usize, const R: usize> Simulation<'_, P, L, C, Rf, A, Ob, N, R> {
    /// The controller (after a run: in its state at the end of it).
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The observer (after a run: what it saw).
    pub fn observer(&self) -> &Ob {
        &self.observer
    }

    /// The settings.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// `x(0)`.
    pub fn x0(&self) -> &[f64; N] {
        &self.x0
    }

    /// `z_m(0)` (as given, or `ξ(x(0))`).
    pub fn zm0(&self) -> &[f64; R] {
        &self.zm0
    }
}

/// The limit of [`within`] for the bound `±bound`: `min(bound, f64::MAX)`, and `f64::MAX` for
/// a NaN bound (which [`check`] never reports), so that one comparison `|v| ≤ limit` also
/// rejects `±∞` and NaN.
fn state_limit(bound: f64) -> f64 {
    if bound < f64::MAX {
        bound
    } else {
        f64::MAX
    }
}

/// Whether every component is finite and within the [`state_limit`] `limit` (the fast path
/// of [`check`]: it is `false` whenever [`check`] finds a failure; a NaN or `±∞` fails the
/// comparison). Branch-free: one comparison a component.
#[inline(always)]
fn within<const K: usize>(s: &[f64; K], limit: f64) -> bool {
    let mut ok = true;
    for &v in s {
        ok &= v.abs() <= limit;
    }
    ok
}

#[cold]
#[inline(never)]
fn check<E, const K: usize>(
    s: &[f64; K],
    component: fn(usize) -> Component,
    bound: f64,
) -> Option<Failure<E>> {
    for (i, &value) in s.iter().enumerate() {
        if !value.is_finite() {
            return Some(Failure::NonFinite {
                component: component(i),
                value,
            });
        }
        if value.abs() > bound {
            return Some(Failure::Diverged {
                component: component(i),
                value,
                bound,
            });
        }
    }
    None
}

#[cold]
#[inline(never)]
fn alpha_failure<E>(alpha: f64, alpha0: f64, ratio_min: f64) -> Failure<E> {
    if alpha * alpha0.signum() <= 0.0 {
        Failure::AlphaSignChange { alpha, alpha0 }
    } else {
        Failure::AlphaSmall {
            alpha,
            alpha0,
            ratio_min,
        }
    }
}

#[cold]
#[inline(never)]
fn fail<E, Rec: Recorder>(
    mut traj: Rec,
    step: usize,
    t: f64,
    x: &[f64],
    failure: Failure<E>,
) -> SimError<E, Rec> {
    traj.finish();
    SimError {
        step,
        t,
        x: x.to_vec(),
        failure,
        partial: Box::new(traj),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fast test says "within" exactly when the slow one finds no failure.
    #[test]
    fn within_agrees_with_check() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -2.0,
            2.0,
            2.5,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
        ];
        for bound in [2.0, 1e6, f64::MAX, f64::INFINITY] {
            let limit = state_limit(bound);
            for a in values {
                for b in values {
                    let s = [a, b];
                    let failure = check::<(), 2>(&s, Component::State, bound);
                    assert_eq!(within(&s, limit), failure.is_none(), "{s:?} bound {bound}");
                }
            }
        }
        assert_eq!(state_limit(f64::NAN), f64::MAX);
    }

    /// A run that reads its reference model's trajectory from a tape computes the bits of
    /// one that integrates it (at one and two RK4 sub-steps, and when it stops early because
    /// the model's state leaves its bound); a tape of another run is refused.
    #[test]
    fn a_taped_run_is_the_run() {
        use crate::plant::{ArmParams, FlexArm};
        use crate::sim::{BuildError, ReferenceTape, Sine};
        use deadzone_core::{Controller, Deadzone, Mode, ReferenceModel, WidthEstimator};

        let arm = FlexArm::new(ArmParams::paper(0.07)).unwrap();
        let design = crate::design::sigma_design(5.0, 3)
            .unwrap()
            .fixed::<3>()
            .unwrap();
        let f = design.f;
        let sine = Sine {
            amp: f[0],
            omega: 3.0,
            bias: 0.0,
        };
        let model = ReferenceModel::new(f).unwrap();
        let controller = || {
            let est = WidthEstimator::new([0.01; 2], 0.0).unwrap();
            Controller::builder(f, design.pb)
                .mode(Mode::Adaptive(est))
                .build()
                .unwrap()
        };
        let zm0 = [0.01, 0.0, 0.0];
        let sim = |config: SimConfig| {
            Simulation::builder(&arm, &arm, controller(), model, sine)
                .actuator(Deadzone::new(0.2, 0.15).unwrap())
                .zm0(zm0)
                .config(config)
        };
        for (substeps, state_bound) in [(1, 1e6), (2, 1e6), (1, 2.0)] {
            let config = SimConfig {
                steps: 2_000,
                substeps,
                state_bound,
                ..SimConfig::default()
            };
            let tape = ReferenceTape::new(model, sine, zm0, &config);
            let alone = sim(config).build().unwrap().run();
            let taped = sim(config).tape(&tape).build().unwrap().run();
            if state_bound == 2.0 {
                let e = alone.as_ref().unwrap_err();
                assert!(e.step < 2_000, "stops early");
                assert!(matches!(e.failure, Failure::Diverged { .. }), "{e}");
            }
            assert_eq!(format!("{taped:?}"), format!("{alone:?}"));
            // The run reads both parts of the tape: one ulp off in either shows.
            for zm in [true, false] {
                let off = tape.nudged(10, zm);
                let read = sim(config).tape(&off).build().unwrap().run();
                assert_ne!(format!("{read:?}"), format!("{alone:?}"), "zm {zm}");
            }
        }
        let config = SimConfig {
            steps: 100,
            ..SimConfig::default()
        };
        let tape = ReferenceTape::new(model, sine, zm0, &config);
        fn refused<T>(b: Result<T, BuildError>) -> &'static str {
            match b {
                Err(BuildError::Tape { reason }) => reason,
                Err(e) => panic!("{e}"),
                Ok(_) => panic!("a tape of another run is taken"),
            }
        }
        let longer = SimConfig {
            steps: 101,
            ..config
        };
        assert!(refused(sim(longer).tape(&tape).build()).contains("shorter"));
        let other = Sine { omega: 2.0, ..sine };
        let b = Simulation::builder(&arm, &arm, controller(), model, other)
            .zm0(zm0)
            .config(config)
            .tape(&tape);
        assert!(refused(b.build()).contains("reference"));
        let b = sim(config).zm0([0.0; 3]).tape(&tape);
        assert!(refused(b.build()).contains("zm0"));
    }
}
