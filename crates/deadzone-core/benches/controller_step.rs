//! One controller-core step (`f64` and `f32`), relative degree 4, adaptive compensator.

use criterion::{criterion_group, criterion_main, Criterion};
use deadzone_core::{Controller, Measurement, Mode, WidthEstimator};
use std::hint::black_box;

fn bench<T>(c: &mut Criterion, name: &str)
where
    T: num_traits::Float + From<f32>,
{
    let t = |x: f32| -> T { x.into() };
    let est = WidthEstimator::new([t(0.0045); 2], t(208.33)).unwrap();
    let mut ctl = Controller::<T, 4>::builder(
        [t(625.0), t(500.0), t(150.0), t(20.0)],
        [t(125.0), t(75.0), t(15.0), t(1.0)],
    )
    .mode(Mode::Adaptive(est))
    .build()
    .unwrap();
    let mut m = Measurement {
        xi: [t(0.1), t(-0.2), t(0.3), t(0.05)],
        zm: [t(0.1), t(-0.19), t(0.29), t(0.0)],
        alpha: t(33.3),
        beta: t(1.5),
        r_d: t(3.0),
    };
    let mut k = 0u32;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            // alternate the sign of w so both rules fire
            m.r_d = if k & 1 == 0 { t(300.0) } else { t(-300.0) };
            black_box(ctl.step(black_box(&m), t(1e-3)).unwrap())
        })
    });
}

fn steps(c: &mut Criterion) {
    bench::<f64>(c, "controller_step_f64");
    bench::<f32>(c, "controller_step_f32");
}

criterion_group!(benches, steps);
criterion_main!(benches);
