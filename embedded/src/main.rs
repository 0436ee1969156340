//! The controller core on a microcontroller: a 1 kHz loop of the flexible-joint arm's
//! compensated controller in `f32`, with no allocation and no `std`.
//!
//! The plant measurement is stubbed (a real firmware reads encoders and computes
//! `ξ = T(x)`, `α`, `β` from them); what this binary proves is that the whole controller
//! core builds, links and fits for `thumbv7em-none-eabihf`, and how a control loop should
//! keep time and handle a refused step.
#![no_std]
#![no_main]

use core::ptr::{read_volatile, write_volatile};

use cortex_m_rt::entry;
use deadzone_core::{
    Controller, Crisp, Deadzone, Measurement, Mode, ReferenceModel, TickClock, WidthEstimator,
};
use panic_halt as _;

/// The control period `T_s` [s]: the loop runs at 1 kHz.
const TS: f32 = 1e-3;
/// The reference `r_d(t) = 625 sin(2π t / 18 s)` repeats every 18 000 control periods.
const PERIOD_TICKS: u64 = 18_000;
/// After this many consecutive refused steps the loop latches a fault (50 ms at 1 kHz).
const FAULT_AFTER: u32 = 50;

/// A memory-mapped stand-in for the sensor interface and the torque command register.
static mut SENSOR: [f32; 4] = [0.0; 4];
static mut TORQUE: f32 = 0.0;
/// Steps the controller refused since reset, and whether the fault is latched: where a
/// debugger, a status register or a fieldbus would read them.
static mut ERRORS: u32 = 0;
static mut FAULT: bool = false;

#[entry]
fn main() -> ! {
    let f = [625.0, 500.0, 150.0, 20.0];
    let estimator = WidthEstimator::new([0.0045; 2], 208.33).unwrap();
    let mut ctl = Controller::<f32, 4, _>::builder(f, [125.0, 75.0, 15.0, 1.0])
        .membership(Crisp)
        .mode(Mode::Adaptive(estimator))
        .build()
        .unwrap();
    let model = ReferenceModel::new(f).unwrap();
    let actuator_model = Deadzone::new(0.2f32, 0.2).unwrap();
    let mut zm = [0.0f32; 4];
    // Time is the integer tick count k (t_k = k T_s), never `t += TS` in f32, which is 70 s
    // late after an hour and stops at 9.1 h. The reference is evaluated at its phase time
    // (k mod 18 000) T_s ∈ [0, 18 s), exact at any k (deadzone_core::clock's test: 10 h).
    let mut clock = TickClock::new(PERIOD_TICKS).unwrap();
    let r_d = |t: f32| 625.0 * libm_sin(t * (2.0 * core::f32::consts::PI / 18.0));
    let mut consecutive_errors = 0u32;
    loop {
        let t = clock.phase_time(TS);
        let xi = unsafe { read_volatile(&raw const SENSOR) };
        let m = Measurement {
            xi,
            zm,
            alpha: 33.333,
            beta: 0.0,
            r_d: r_d(t),
        };
        let faulted = unsafe { read_volatile(&raw const FAULT) };
        let torque = match ctl.step(&m, TS) {
            Ok(step) if !faulted => {
                consecutive_errors = 0;
                // On hardware the deadzone is in the drive; the model is only for logging.
                let _expected_u = actuator_model.apply(step.v);
                step.v
            }
            Ok(_) => 0.0,
            Err(_error) => {
                // A refused step (a NaN or infinite measurement, a singular α, an overflow)
                // leaves the controller exactly as it was, d̂ included, so the next good
                // sample continues where it stopped. Meanwhile the only safe command is
                // zero torque: holding the last one would drive the joint blind.
                //
                // A real firmware would also: log `_error` (it names the signal, e.g.
                // `xi[2] is not finite`) with `clock.ticks()`; latch a fault after K
                // consecutive errors (below), which opens the drive's enable, applies the
                // brake and reports over the fieldbus; and clear it only on an operator
                // reset after the sensor chain is checked, re-initialising z_m from the
                // measured ξ so that the tracking error does not jump.
                consecutive_errors = consecutive_errors.saturating_add(1);
                let errors = unsafe { read_volatile(&raw const ERRORS) };
                unsafe { write_volatile(&raw mut ERRORS, errors.saturating_add(1)) };
                if consecutive_errors >= FAULT_AFTER {
                    unsafe { write_volatile(&raw mut FAULT, true) };
                }
                0.0
            }
        };
        unsafe { write_volatile(&raw mut TORQUE, torque) };
        // The reference model only sees the phase time and a finite r_d; if its step is
        // ever refused (an overflow), it keeps its state like the controller.
        if let Ok(next) = model.try_rk4_step(&zm, t, TS, r_d) {
            zm = next;
        }
        clock.advance();
    }
}

/// `sin` without `std`, through `num-traits`' libm-backed `Float` (the core's own scalar trait).
fn libm_sin(x: f32) -> f32 {
    use deadzone_core::num_traits::Float;
    x.sin()
}
