//! Firmware to copy: the flexible-joint arm's adaptive deadzone compensator on an STM32F4
//! (Cortex-M4F, `f32`), run by the SysTick timer interrupt every `T_s` = 1 ms, with no
//! allocation and no `std`.
//!
//! What you change for your machine is marked `BOARD:`:
//! - [`read_encoders`]: read your encoder counters; the estimator [`ESTIMATOR`] turns them
//!   into the state estimate `x̂` (`arm::Ekf`, the Kalman filter on the arm's model, or
//!   `arm::Encoders`, angles as counted and velocities by the filtered difference of
//!   `deadzone_core::estimator::Difference`), and `arm::measure` computes `ξ = T(x̂)`,
//!   `α(x̂)`, `β(x̂)` of the arm: for your plant, its sensors and its forms (in `src/arm.rs`;
//!   docs/firmware.md says how to get the formulas);
//! - [`ESTIMATOR`] and its settings ([`EKF`] or [`OMEGA_F`], the velocity filter's
//!   bandwidth), and [`V_MAX`], the drive's torque limit;
//! - [`command`]: write the actuator command (a PWM duty, a DAC, a drive's torque register);
//! - [`CORE_HZ`]: the core clock SysTick counts (16 MHz is the STM32F4's HSI after reset;
//!   168 MHz once your clock setup runs the PLL);
//! - the gains in [`controller`] (from `deadzone analyze` / your design).
//!
//! Time is the integer tick count `k` (`t_k = k T_s`), never `t += T_s` in `f32` (70 s late
//! after an hour, stopped at 9.1 h). A refused step (a NaN or infinite measurement, a
//! singular `α`, an overflow) outputs zero torque, is counted, and after [`FAULT_AFTER`] in a
//! row latches a fault that only a reset clears.
#![no_std]
#![no_main]

use core::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::{entry, exception};
use deadzone_core::num_traits::Float;
use deadzone_core::{
    Controller, Crisp, Drive, Error, Measurement, Mode, ReferenceModel, TickClock, WidthEstimator,
};
use panic_halt as _;

mod arm;

/// BOARD: the core clock that SysTick counts \[Hz\].
const CORE_HZ: u32 = 16_000_000;
/// The control period `T_s` \[s\] (1 kHz) and the same in SysTick counts.
const TS: f32 = 1e-3;
const TICKS_PER_PERIOD: u32 = CORE_HZ / 1000;
/// The reference `r_d(t) = 625 sin(2π t / 18 s)` repeats every 18 000 control periods.
const PERIOD_TICKS: u64 = 18_000;
/// After this many consecutive refused steps the fault latches (50 ms at 1 kHz).
const FAULT_AFTER: u32 = 50;

/// Steps refused since reset, and the fault latch: what a debugger, a status register or a
/// fieldbus reads.
static ERRORS: AtomicU32 = AtomicU32::new(0);
static FAULT: AtomicBool = AtomicBool::new(false);

/// BOARD: the state estimator (docs/firmware.md, "Which estimator"): the Kalman filter on
/// the arm's model ([`Kind::Ekf`], the settings [`EKF`]) or the filtered difference of the
/// counts ([`Kind::Difference`], the bandwidth [`OMEGA_F`]).
const ESTIMATOR: Kind = Kind::Ekf;
/// BOARD: the filter bandwidth `ω_f` \[rad/s\] of the velocity estimates (docs/sensing.md).
const OMEGA_F: f32 = 100.0;
/// BOARD: the Kalman filter's settings (docs/sensing.md, `kind = "ekf"`): the arm at rest at
/// reset within 1e-3 rad, rad/s; the input disturbance's change a period `σ_δ = d_nom/200`
/// \[N m\] with `d_nom = 0.2` N m; no input noise.
const EKF: arm::EkfSettings = arm::EkfSettings {
    p0_sd: [1e-3; 4],
    input_sd: 0.0,
    disturbance_sd: 0.2 / 200.0,
    ts: TS,
    substeps: 1,
};

/// The estimators to choose from (the one [`ESTIMATOR`] does not name is never built).
#[allow(dead_code)]
enum Kind {
    Difference,
    Ekf,
}

/// BOARD: the drive's torque limit `|v| ≤ v_max` \[N m\].
const V_MAX: f32 = 20.0;

/// BOARD: read the two encoder counters, 16 bits a revolution (the register wraps every
/// revolution, [`arm::Encoder`] unwraps it): the link's (`x1`) and the motor's (`x3`), in
/// that order. On an STM32F4 these are two timers in encoder mode (`TIMx->CNT`, the timer's
/// auto-reload at 65 535). This stub returns the arm at rest.
#[inline(never)]
fn read_encoders() -> (u16, u16) {
    (0, 0)
}

/// BOARD: write the torque command `v` \[N m\] to the drive. The deadzone is in the drive:
/// the firmware outputs `v`, the drive makes `u = N(v)` of it.
#[inline(never)]
fn command(v: f32) {
    // A register stand-in that the optimizer cannot remove.
    static TORQUE: AtomicU32 = AtomicU32::new(0);
    TORQUE.store(v.to_bits(), Ordering::Relaxed);
}

/// The controller of docs/scenario.md's `flex` case (`F` from `(s + 5)⁴`, `Pb`, `γ`, `k_e`).
fn controller() -> Result<Controller<f32, 4, Crisp>, Error> {
    let estimator = WidthEstimator::new([0.0045; 2], 208.33)?;
    Controller::builder([625.0, 500.0, 150.0, 20.0], [125.0, 75.0, 15.0, 1.0])
        .membership(Crisp)
        .mode(Mode::Adaptive(estimator))
        .build()
}

/// Everything the control interrupt keeps between periods.
struct Loop {
    estimator: arm::Estimator,
    /// The input \[N m\] believed applied over the period since the last reading.
    believed: f32,
    ctl: Controller<f32, 4, Crisp>,
    drive: Drive<f32>,
    model: ReferenceModel<f32, 4>,
    zm: [f32; 4],
    clock: TickClock,
    consecutive_errors: u32,
}

impl Loop {
    fn new() -> Result<Self, Error> {
        Ok(Self {
            estimator: match ESTIMATOR {
                Kind::Difference => arm::Estimator::Difference(arm::Encoders::new(OMEGA_F, TS)?),
                Kind::Ekf => arm::Estimator::Kalman(arm::Ekf::new(&EKF)?),
            },
            believed: 0.0,
            ctl: controller()?,
            // The saturation only: the computation delay is the machine's own, not added here.
            drive: Drive::new(Some(V_MAX), 0)?,
            model: ReferenceModel::new([625.0, 500.0, 150.0, 20.0])?,
            zm: [0.0; 4],
            // (k mod 18 000) T_s ∈ [0, 18 s): the reference's phase time, exact at any k.
            clock: TickClock::new(PERIOD_TICKS)?,
            consecutive_errors: 0,
        })
    }

    /// One control period: read the encoders, estimate the state, measure, step, command,
    /// advance the reference model and time.
    fn period(&mut self) {
        let t = self.clock.phase_time(TS);
        let (link, motor) = read_encoders();
        let step = self
            .estimator
            .estimate(link, motor, self.believed)
            .and_then(|x| {
                let s = arm::measure(&x);
                let m = Measurement {
                    xi: s.xi,
                    zm: self.zm,
                    alpha: s.alpha,
                    beta: s.beta,
                    r_d: r_d(t),
                };
                self.ctl.step(&m, TS)
            });
        let v = match step {
            Ok(step) if !FAULT.load(Ordering::Relaxed) => {
                self.consecutive_errors = 0;
                step.v
            }
            Ok(_) => 0.0,
            Err(_error) => {
                // The controller is unchanged (d̂ included): the next good sample continues
                // where it stopped. Meanwhile the only safe command is zero torque. A real
                // firmware also logs `_error` (it names the signal, e.g. `xi[2] is not
                // finite`) with the tick count, opens the drive's enable and applies the
                // brake when the fault latches, and clears it only on an operator reset,
                // re-initialising z_m from the measured ξ.
                self.consecutive_errors = self.consecutive_errors.saturating_add(1);
                ERRORS.fetch_add(1, Ordering::Relaxed);
                if self.consecutive_errors >= FAULT_AFTER {
                    FAULT.store(true, Ordering::Relaxed);
                }
                0.0
            }
        };
        let applied = self.drive.command(v);
        command(applied);
        self.believed = arm::believed(applied, self.ctl.dhat());
        // The reference model sees the phase time and a finite r_d; a refused step (an
        // overflow) keeps its state, like the controller.
        if let Ok(next) = self.model.try_rk4_step(&self.zm, t, TS, r_d) {
            self.zm = next;
        }
        self.clock.advance();
    }
}

/// The reference input `r_d(t) = 625 sin(2π t / 18 s)` \[rad/s⁴\] (`z_m1` of 1 rad).
fn r_d(t: f32) -> f32 {
    625.0 * (t * (2.0 * core::f32::consts::PI / 18.0)).sin()
}

#[entry]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().unwrap();
    // BOARD: clocks, GPIO, encoder timers, PWM come here.
    let syst: &mut SYST = &mut cp.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(TICKS_PER_PERIOD - 1);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();
    loop {
        // Everything happens in the interrupt; sleep until it.
        cortex_m::asm::wfi();
    }
}

/// The control interrupt, every `T_s`.
#[exception]
fn SysTick() {
    // cortex-m-rt makes this `static mut` a `&mut` owned by the handler alone.
    static mut LOOP: Option<Loop> = None;
    if LOOP.is_none() {
        match Loop::new() {
            Ok(l) => *LOOP = Some(l),
            Err(_) => {
                // Parameters the core refuses: never run, command nothing, latch.
                FAULT.store(true, Ordering::Relaxed);
                command(0.0);
                return;
            }
        }
    }
    if let Some(l) = LOOP {
        l.period();
    }
}
