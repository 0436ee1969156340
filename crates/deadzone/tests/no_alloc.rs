//! The simulation loop allocates nothing after start-up: a counting global allocator shows
//! that a run of 10 control steps and runs of 10 000 and 40 000 steps (past two progress
//! reports) make the same number of allocations, for the hand-coded normal form and for the
//! engine, with the deadzone and the adaptive compensator in the loop, assembled by the
//! builder, and watched by a progress observer and the Lyapunov recorder.

// A global allocator implements the unsafe trait `GlobalAlloc`; only this test needs it.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use deadzone::core::{Controller, Deadzone, Mode, ReferenceModel, WidthEstimator};
use deadzone::design::sigma_design;
use deadzone::normal_form::Engine;
use deadzone::plant::{ArmParams, ControlAffine, FlexArm, Linearization, ModelPlant};
use deadzone::scenario::Scenario;
use deadzone::sim::{
    LyapunovFunction, LyapunovRecorder, Progress, SimConfig, Simulation, Sine, PROGRESS_EVERY,
};

/// Counts every allocation and reallocation (a growing `Vec` reallocates) of the thread
/// that makes it: the test harness's own threads (output capture, the other test binary's
/// threads under load) allocate whenever they like, and must not change the count of the
/// thread that runs the loop.
struct Counting;

thread_local! {
    /// Allocations made by this thread (const-initialized: reading it never allocates).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: a thread being torn down may still allocate after its locals are gone.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

fn allocations_so_far() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The allocations made by one run over `steps` control periods of the arm (`b = 0` with
/// relative degree 4, `b = 0.07` with 3), everything built beforehand (the builder's
/// `build` included: the run is what is counted).
fn allocations<P: ControlAffine<4>, L: Linearization<4, R>, const R: usize>(
    arm: &P,
    lin: &L,
    steps: usize,
) -> usize {
    let design = sigma_design(5.0, R).unwrap().fixed::<R>().unwrap();
    let controller = Controller::builder(design.f, design.pb)
        .mode(Mode::Adaptive(WidthEstimator::new([1.0; 2], 0.1).unwrap()))
        .build()
        .unwrap();
    let dz = Deadzone::new(0.2, 0.2).unwrap();
    let reference = Sine {
        amp: design.f[0],
        omega: 2.0 * std::f64::consts::PI / 6.0,
        bias: 0.0,
    };
    let mut reports = 0u64;
    let progress = Progress(|n: u64| reports += n);
    let lyapunov = LyapunovRecorder::new(LyapunovFunction::of_design(&design, [1.0; 2], [0.2; 2]));
    let mut sim = Simulation::builder(
        arm,
        lin,
        controller,
        ReferenceModel::new(design.f).unwrap(),
        reference,
    )
    .actuator(&dz)
    .config(SimConfig {
        ts: 1e-3,
        steps,
        ..SimConfig::default()
    })
    .observer((progress, lyapunov))
    .build()
    .unwrap();
    let before = allocations_so_far();
    let traj = sim.run().expect("the run completes");
    let after = allocations_so_far();
    assert_eq!(traj.len(), steps + 1);
    assert_eq!(sim.observer().1.values().len(), steps + 1);
    drop(traj);
    drop(sim);
    assert_eq!(
        reports, steps as u64,
        "the progress reports add up to the steps"
    );
    after - before
}

fn same_for_every_length<P: ControlAffine<4>, L: Linearization<4, R>, const R: usize>(
    label: &str,
    arm: &P,
    lin: &L,
) {
    let short = allocations::<P, L, R>(arm, lin, 10);
    assert!(
        short > 0,
        "{label}: the trajectory is allocated at start-up"
    );
    for steps in [10_000, 2 * PROGRESS_EVERY + 7_000] {
        let long = allocations::<P, L, R>(arm, lin, steps);
        assert_eq!(
            long, short,
            "{label}: {steps} steps allocate {long} times, 10 steps {short} times"
        );
    }
}

/// The counter is per thread, so other tests and the harness cannot disturb it.
#[test]
fn the_loop_allocates_nothing_after_start_up() {
    let flex = FlexArm::new(ArmParams::paper(0.0)).unwrap();
    same_for_every_length::<_, _, 4>("flex, hand-coded", &flex, &flex);
    same_for_every_length::<_, _, 4>("flex, engine", &flex, &Engine::<_, 4, 4>::new(flex));
    let damp = FlexArm::new(ArmParams::paper(0.07)).unwrap();
    same_for_every_length::<_, _, 3>("flexdamp, hand-coded", &damp, &damp);
    same_for_every_length::<_, _, 3>("flexdamp, engine", &damp, &Engine::<_, 4, 3>::new(damp));
    // The arm written as text, its normal form compiled (traced once when the engine is
    // made), as `deadzone run` makes it.
    let text = Scenario::from_toml(include_str!("../../../examples/arm_text.toml")).unwrap();
    let text = ModelPlant::new(text.model.as_ref().unwrap()).unwrap();
    let compiled = Engine::<_, 4, 3>::compiled(&text);
    assert!(compiled.is_compiled(), "the text arm is compiled");
    same_for_every_length::<_, _, 3>("text arm, compiled engine", &text, &compiled);
}

/// The robust mode's loop (issue 11): the regressor over dual numbers (its evaluation point
/// allocated once), the observer and the identifier allocate nothing per step either.
#[test]
fn the_robust_loop_allocates_nothing_after_start_up() {
    use deadzone::core::Crisp;
    use deadzone::robust::{
        arm_model, Degree, InputRegressor, ObserverOrder, ParamModel, RobustConfig, RobustLaw,
        REGRESSORS,
    };
    let arm = FlexArm::new(ArmParams::paper(0.07)).unwrap();
    let design = sigma_design(5.0, 3).unwrap().fixed::<3>().unwrap();
    let run = |steps: usize| {
        let cfg = RobustConfig {
            f: design.f,
            omega_o: 250.0,
            ts: 1e-3,
            k_i: 0.0,
            identify: true,
            d0: [0.0; 2],
            d_max: [0.5; 2],
            margin: 0.5,
            prior_c: [1.0; REGRESSORS],
            prior_d: [1.0; 2],
            alpha_min: 1e-9,
            xi0: [0.0; 3],
            drive: deadzone::core::Drive::ideal(),
        };
        let core = <Degree<3> as ObserverOrder<3>>::build(&cfg, Crisp).unwrap();
        let sens = ParamModel::new(&arm_model(&ArmParams::paper(0.07)), None).unwrap();
        let law = RobustLaw::new(&arm, core, Some(InputRegressor::new(sens)));
        let dz = Deadzone::new(0.2, 0.2).unwrap();
        let reference = Sine {
            amp: design.f[0],
            omega: 2.0 * std::f64::consts::PI / 6.0,
            bias: 0.0,
        };
        let mut sim = Simulation::builder(
            &arm,
            &arm,
            law,
            ReferenceModel::new(design.f).unwrap(),
            reference,
        )
        .actuator(&dz)
        .config(SimConfig {
            ts: 1e-3,
            steps,
            ..SimConfig::default()
        })
        .build()
        .unwrap();
        let before = allocations_so_far();
        let traj = sim.run().expect("the run completes");
        let after = allocations_so_far();
        assert_eq!(traj.len(), steps + 1);
        after - before
    };
    let short = run(10);
    let long = run(10_000);
    assert_eq!(
        long, short,
        "10 000 steps allocate {long} times, 10 steps {short} times"
    );
}

/// The allocations of one run over `steps` of the arm (flex, hand-coded) into a fresh
/// `recorder()`, everything built beforehand.
fn allocations_into<Rec: deadzone::sim::Recorder + std::fmt::Debug>(
    steps: usize,
    recorder: impl Fn() -> Rec,
) -> (usize, Rec) {
    let arm = FlexArm::new(ArmParams::paper(0.0)).unwrap();
    let design = sigma_design(5.0, 4).unwrap().fixed::<4>().unwrap();
    let controller = Controller::builder(design.f, design.pb)
        .mode(Mode::Adaptive(WidthEstimator::new([1.0; 2], 0.1).unwrap()))
        .build()
        .unwrap();
    let dz = Deadzone::new(0.2, 0.2).unwrap();
    let reference = Sine {
        amp: design.f[0],
        omega: 2.0 * std::f64::consts::PI / 6.0,
        bias: 0.0,
    };
    let mut sim = Simulation::builder(
        &arm,
        &arm,
        controller,
        ReferenceModel::new(design.f).unwrap(),
        reference,
    )
    .actuator(&dz)
    .config(SimConfig {
        ts: 1e-3,
        steps,
        ..SimConfig::default()
    })
    .build()
    .unwrap();
    let rec = recorder();
    let before = allocations_so_far();
    let rec = sim.run_into(rec).expect("the run completes");
    (allocations_so_far() - before, rec)
}

/// The metrics-only recorder of the studies and the bounded recording (decimated: a limit
/// of 1 000 rows) allocate at start-up only, whatever the length of the run.
#[test]
fn the_recorders_allocate_nothing_after_start_up() {
    use deadzone::metrics::OnlineMetrics;
    use deadzone::recording::Recording;
    use deadzone::study::profile::OnlineProfile;
    let metrics_only = || (OnlineMetrics::default(), OnlineProfile::default());
    let (short, _) = allocations_into(10, metrics_only);
    for steps in [10_000, 2 * PROGRESS_EVERY + 7_000] {
        let (long, rec) = allocations_into(steps, metrics_only);
        assert_eq!(
            long, short,
            "metrics only: {steps} steps allocate {long} times, 10 steps {short}"
        );
        assert_eq!(rec.0.metrics().samples, steps + 1);
    }
    let bounded = || Recording::with_limit(1_000);
    let (short, _) = allocations_into(10, bounded);
    for steps in [10_000, 2 * PROGRESS_EVERY + 7_000] {
        let (long, rec) = allocations_into(steps, bounded);
        assert_eq!(
            long, short,
            "bounded: {steps} steps allocate {long} times, 10 steps {short}"
        );
        assert!(rec.every() > 1 && rec.trajectory().len() <= 1_000);
        assert_eq!(rec.metrics().samples, steps + 1);
    }
}

/// The loop behind sensors, an estimator and a drive (the difference estimator, the extended
/// Kalman filter, the joint filter on `[x; I, M, b]` and the high-gain observer, noisy 16-bit
/// encoders read one period late, a saturating drive with one period of delay) allocates at
/// start-up only.
#[test]
fn the_sensed_loop_allocates_nothing_after_start_up() {
    use deadzone::core::{Crisp, Drive};
    use deadzone::robust::{
        arm_model, Degree, InputRegressor, ObserverOrder, ParamModel, RobustConfig, RobustLaw,
        REGRESSORS,
    };
    use deadzone::scenario::Channel;
    use deadzone::sensing::{
        ChannelFunctions, DifferenceEstimator, Ekf, EkfSettings, HighGainEstimator,
        HighGainSettings, Joint, JointModel, Measured, Sensed, Sensors, StateEstimator,
    };
    let params = ArmParams::paper(0.0);
    let arm = FlexArm::new(params).unwrap();
    let text = arm_model(&params);
    let design = sigma_design(5.0, 4).unwrap().fixed::<4>().unwrap();
    let channel = |of: &str, state: usize| Channel {
        name: "encoder".into(),
        of: of.into(),
        state: Some(state),
        quantum: 2.0 * std::f64::consts::PI / 65536.0,
        noise_sd: 1e-5,
        bias: 0.0,
        delay: 1,
        rate: Some(state + 1),
    };
    let channels = [channel("x1", 0), channel("x3", 2)];
    let run = |steps: usize, kind: &str| {
        let cfg = RobustConfig {
            f: design.f,
            omega_o: 250.0,
            ts: 1e-3,
            k_i: 0.0,
            identify: true,
            d0: [0.0; 2],
            d_max: [0.5; 2],
            margin: 0.5,
            prior_c: [1.0; REGRESSORS],
            prior_d: [1.0; 2],
            alpha_min: 1e-9,
            xi0: [0.0; 4],
            drive: Drive::new(Some(5.0), 1).unwrap(),
        };
        let core = <Degree<4> as ObserverOrder<4>>::build(&cfg, Crisp).unwrap();
        let sens = ParamModel::new(&text, None).unwrap();
        let law = RobustLaw::new(&arm, core, Some(InputRegressor::new(sens)));
        let estimator = if kind == "high_gain" {
            let settings = HighGainSettings {
                epsilon: 0.05,
                bounds: [2.0, 2.0, 40.0, 40.0],
                channel: 0,
                x0: [0.0; 4],
                ts: 1e-3,
            };
            StateEstimator::Model(Box::new(
                HighGainEstimator::new(&arm, &arm, &settings).unwrap(),
            ))
        } else if kind == "kalman" {
            let settings = EkfSettings {
                x0: [0.0; 4],
                p0_sd: [1e-3; 4],
                input_sd: 0.0,
                disturbance_sd: 1e-3,
                param_rel: 0.02,
                state_sd: [0.0; 4],
                ts: 1e-3,
                substeps: 1,
            };
            let functions = ChannelFunctions::new(&channels, &text).unwrap();
            StateEstimator::Model(Box::new(
                Ekf::<_, 4, 5>::new(
                    &arm,
                    functions,
                    &channels,
                    Some(ParamModel::new(&text, None).unwrap()),
                    &settings,
                )
                .unwrap(),
            ))
        } else if kind == "joint" {
            // The joint filter on [x; I, M, b] (z of 7 entries, δ the 8th).
            let model = JointModel::new(&text, &["I".into(), "M".into(), "b".into()]).unwrap();
            let mut x0 = [0.0; 7];
            x0[4..].copy_from_slice(model.nominal());
            let settings = EkfSettings {
                x0,
                p0_sd: [1e-3, 1e-3, 1e-3, 1e-3, 0.05, 0.05, 0.0],
                input_sd: 0.0,
                disturbance_sd: 1e-3,
                param_rel: 0.0,
                state_sd: [0.0; 7],
                ts: 1e-3,
                substeps: 1,
            };
            let functions = ChannelFunctions::new(&channels, &text).unwrap();
            let ekf = Ekf::<_, 7, 8>::new(model, functions, &channels, None, &settings).unwrap();
            StateEstimator::Model(Box::new(Joint::<_, 7>::new(ekf, 4)))
        } else {
            StateEstimator::Difference(DifferenceEstimator::new(&channels, 100.0, 1e-3).unwrap())
        };
        let measured = Measured::new(
            &arm,
            Sensors::new(&channels, &text, 3).unwrap(),
            estimator,
            cfg.drive,
        );
        let law = Sensed::new(law, Some(measured));
        let dz = Deadzone::new(0.2, 0.2).unwrap();
        let reference = Sine {
            amp: design.f[0],
            omega: 2.0 * std::f64::consts::PI / 6.0,
            bias: 0.0,
        };
        let mut sim = Simulation::builder(
            &arm,
            &arm,
            law,
            ReferenceModel::new(design.f).unwrap(),
            reference,
        )
        .actuator(&dz)
        .config(SimConfig {
            ts: 1e-3,
            steps,
            ..SimConfig::default()
        })
        .build()
        .unwrap();
        let before = allocations_so_far();
        let traj = sim.run().expect("the run completes");
        let after = allocations_so_far();
        assert_eq!(traj.len(), steps + 1);
        after - before
    };
    for kind in ["difference", "kalman", "joint", "high_gain"] {
        let (short, long) = (run(10, kind), run(10_000, kind));
        assert_eq!(
            long, short,
            "{kind}: 10 000 steps allocate {long} times, 10 steps {short} times"
        );
    }
}

/// The loop of a square plant (`mimo::simulate`, the two-link arm under `dzcomp`): a run of
/// 10 control steps and one of 2 000 make the same number of allocations (the recorder's
/// columns are reserved before the loop; the normal form, the controller and the RK4 steps
/// work on fixed arrays). The first run also makes the native code of the channels'
/// programs, which later runs take from the process's cache: it is left out.
#[cfg(feature = "scenario-files")]
#[test]
fn the_square_loop_allocates_nothing_after_start_up() {
    use deadzone::mimo::simulate_m;
    use deadzone::scenario::Condition;
    let path = format!(
        "{}/../../examples/two_link_arm.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let s = Scenario::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
    let (plant, _, design) = s.square_design().unwrap();
    let count = |steps: usize| {
        let config = SimConfig {
            steps,
            ..SimConfig::default()
        };
        let before = allocations_so_far();
        let r = simulate_m(&plant, &design, Condition::Dzcomp, &config).unwrap();
        let after = allocations_so_far();
        assert_eq!(r.len(), steps + 1);
        drop(r);
        after - before
    };
    count(10);
    assert_eq!(count(10), count(2_000));
}
