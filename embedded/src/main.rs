//! The controller core on a microcontroller: a 1 kHz loop of the flexible-joint arm's
//! compensated controller in `f32`, with no allocation and no `std`.
//!
//! The plant measurement is stubbed (a real firmware reads encoders and computes
//! `ξ = T(x)`, `α`, `β` from them); what this binary proves is that the whole controller
//! core builds, links and fits for `thumbv7em-none-eabihf`.
#![no_std]
#![no_main]

use core::ptr::{read_volatile, write_volatile};

use cortex_m_rt::entry;
use deadzone_core::{Controller, Crisp, Deadzone, Measurement, Mode, ReferenceModel, WidthEstimator};
use panic_halt as _;

/// A memory-mapped stand-in for the sensor interface and the torque command register.
static mut SENSOR: [f32; 4] = [0.0; 4];
static mut TORQUE: f32 = 0.0;

#[entry]
fn main() -> ! {
    const TS: f32 = 1e-3;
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
    let mut t = 0.0f32;
    let r_d = |t: f32| 625.0 * libm_sin(t * (2.0 * core::f32::consts::PI / 18.0));
    loop {
        let xi = unsafe { read_volatile(&raw const SENSOR) };
        let m = Measurement { xi, zm, alpha: 33.333, beta: 0.0, r_d: r_d(t) };
        if let Ok(step) = ctl.step(&m, TS) {
            // On hardware the deadzone is in the drive; the model is only used for logging.
            let _expected_u = actuator_model.apply(step.v);
            unsafe { write_volatile(&raw mut TORQUE, step.v) };
        }
        zm = model.rk4_step(&zm, t, TS, r_d);
        t += TS;
    }
}

/// `sin` without `std`, through `num-traits`' libm-backed `Float` (the core's own scalar trait).
fn libm_sin(x: f32) -> f32 {
    use deadzone_core::num_traits::Float;
    x.sin()
}
