//! The arithmetic of a successful step is pinned: a hash of every output bit of many steps
//! (all modes, both memberships, bounds, `f64` and `f32`, the reference model) must equal
//! the value recorded before input validation was added (commit 1d3281b). Validation may
//! only add checks; it must not change a single rounding of a step that succeeds, because
//! the simulator's results are compared bit for bit with an independent implementation.

use deadzone_core::{
    Controller, Crisp, Measurement, Membership, Mode, ReferenceModel, Tanh, WidthEstimator,
};

/// FNV-1a over 64-bit words.
struct Fnv(u64);

impl Fnv {
    fn eat(&mut self, word: u64) {
        for b in word.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
}

/// A reproducible stream of values in `[-1, 1)` (64-bit LCG, top 53 bits).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn run64<M: Membership<f64> + Copy>(mode: Mode<f64>, membership: M, h: &mut Fnv) {
    let mut c =
        Controller::<f64, 4>::builder([625.0, 500.0, 150.0, 20.0], [125.0, 75.0, 15.0, 1.0])
            .membership(membership)
            .mode(mode)
            .dhat0([0.05, 0.1])
            .build()
            .unwrap();
    let mut g = Lcg(7);
    for _ in 0..5000 {
        let m = Measurement {
            xi: [0.01 * g.next(), 0.1 * g.next(), g.next(), 10.0 * g.next()],
            zm: [0.01 * g.next(), 0.1 * g.next(), g.next(), 10.0 * g.next()],
            alpha: 33.3 + g.next(),
            beta: 5.0 * g.next(),
            r_d: 300.0 * g.next(),
        };
        let s = c.step(&m, 1e-3).unwrap();
        for x in [
            s.r,
            s.w,
            s.basis[0],
            s.basis[1],
            s.w_f,
            s.v,
            s.sigma,
            s.ztilde_norm,
        ] {
            h.eat(x.to_bits());
        }
        for x in s.dhat.iter().chain(c.dhat().iter()) {
            h.eat(x.to_bits());
        }
    }
}

fn run32(mode: Mode<f32>, h: &mut Fnv) {
    let mut c = Controller::<f32, 3>::builder([125.0, 75.0, 15.0], [25.0, 10.0, 1.0])
        .mode(mode)
        .build()
        .unwrap();
    let mut g = Lcg(11);
    for _ in 0..5000 {
        let mut v = || g.next() as f32;
        let m = Measurement {
            xi: [0.01 * v(), 0.1 * v(), v()],
            zm: [0.01 * v(), 0.1 * v(), v()],
            alpha: 0.2333 + 0.01 * v(),
            beta: v(),
            r_d: 100.0 * v(),
        };
        let s = c.step(&m, 1e-3).unwrap();
        for x in [s.r, s.w, s.w_f, s.v, s.sigma, s.ztilde_norm] {
            h.eat(u64::from(x.to_bits()));
        }
        for x in c.dhat() {
            h.eat(u64::from(x.to_bits()));
        }
    }
}

#[test]
fn successful_steps_are_bit_identical_to_the_unvalidated_core() {
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    let est = WidthEstimator::new([0.0045, 0.005], 208.33).unwrap();
    let bounded = WidthEstimator::new([0.5, 0.4], 2.0)
        .unwrap()
        .with_bounds([0.3, 0.25])
        .unwrap();
    let tanh = Tanh::new(0.01).unwrap();
    for mode in [
        Mode::Off,
        Mode::Fixed,
        Mode::Adaptive(est),
        Mode::Adaptive(bounded),
    ] {
        run64(mode, Crisp, &mut h);
        run64(mode, tanh, &mut h);
    }
    let est32 = WidthEstimator::new([91.8f32, 91.8], 0.29).unwrap();
    run32(Mode::Adaptive(est32), &mut h);
    run32(Mode::Fixed, &mut h);
    let model = ReferenceModel::new([625.0, 500.0, 150.0, 20.0]).unwrap();
    let mut zm = [0.0; 4];
    for k in 0..5000 {
        // A polynomial r_d: no libm rounding in the pin.
        zm = model.rk4_step(&zm, k as f64 * 1e-3, 1e-3, |t| 625.0 * t * (1.0 - t));
        for x in zm {
            h.eat(x.to_bits());
        }
    }
    assert_eq!(h.0, 0xd0fe_5edb_6f5a_9173, "hash {:#018x}", h.0);
}
