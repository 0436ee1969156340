//! The plant's sensors: the channels of `[sensors]` sampled at the control instants, as the
//! controller receives them (docs/sensing.md, "Sensors").

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::spec::{Channel, MAX_DELAY};
use super::SensingError;
use crate::expr::{parse, Program};
use crate::plant::ModelSpec;

/// The most channels a run measures.
pub const MAX_CHANNELS: usize = 8;

/// The signals `c(x)` of the channels, compiled for a plant written as text (the true
/// plant's parameters for the sensors, the nominal plant's for an estimator's model of them).
#[derive(Debug, Clone)]
pub struct ChannelFunctions {
    program: Program,
    count: usize,
}

impl ChannelFunctions {
    /// The channels' `c(x)` over the states and parameters of `model`.
    pub fn new(channels: &[Channel], model: &ModelSpec) -> Result<Self, SensingError> {
        if channels.len() > MAX_CHANNELS {
            return Err(SensingError::TooManyChannels(channels.len()));
        }
        let states = model.state_names();
        let vars: Vec<&str> = states.iter().map(String::as_str).collect();
        let names: Vec<&str> = model.params.keys().map(String::as_str).collect();
        let values: Vec<f64> = model.params.values().copied().collect();
        let exprs = channels
            .iter()
            .enumerate()
            .map(|(i, c)| {
                parse(&c.of, &vars, &names).map_err(|e| SensingError::Channel {
                    index: i,
                    source: e,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let refs: Vec<_> = exprs.iter().collect();
        let program = Program::new(&refs, &values).map_err(|e| SensingError::Channel {
            index: 0,
            source: e,
        })?;
        Ok(Self {
            program,
            count: channels.len(),
        })
    }

    /// The number of channels.
    pub fn count(&self) -> usize {
        self.count
    }

    /// `c(x)`, one entry a channel (the rest 0), over any scalar (dual numbers give the
    /// channels' Jacobian).
    #[inline]
    pub fn eval<D: crate::scalar::Scalar, const N: usize>(&self, x: &[D; N]) -> [D; MAX_CHANNELS] {
        let mut out = [D::zero(); MAX_CHANNELS];
        self.program.eval_array(x, &mut out[..self.count]);
        out
    }
}

/// One channel's sampling: its settings and the samples not yet delivered.
#[derive(Debug, Clone)]
struct Sampler {
    quantum: f64,
    noise_sd: f64,
    bias: f64,
    delay: usize,
    /// The last `delay + 1` samples, sample `j` at `j mod (delay + 1)`.
    history: [f64; MAX_DELAY + 1],
}

/// The sensors of a run: at each control instant `k`, channel `i` reads
///
/// ```text
/// s_k = c_i(x_k) + bias_i + n_k,     n_k ~ N(0, noise_sd_i²)   (drawn only when noise_sd_i > 0)
/// q_k = q_i · round(s_k / q_i)       (nearest count, ties away from 0; s_k when q_i = 0)
/// m_k = q_{k − delay_i}              (q_0 before the first sample that old)
/// ```
///
/// The noise comes from one ChaCha8 generator seeded with `[sensors] seed`, drawn channel by
/// channel at every instant, each draw a Box–Muller normal from two 53-bit uniforms.
#[derive(Debug, Clone)]
pub struct Sensors {
    functions: ChannelFunctions,
    samplers: Vec<Sampler>,
    seed: u64,
    rng: ChaCha8Rng,
    k: usize,
}

impl Sensors {
    /// The sensors `channels` on the true plant `model` (as text), noise seeded by `seed`.
    pub fn new(channels: &[Channel], model: &ModelSpec, seed: u64) -> Result<Self, SensingError> {
        let samplers = channels
            .iter()
            .map(|c| Sampler {
                quantum: c.quantum,
                noise_sd: c.noise_sd,
                bias: c.bias,
                delay: c.delay.min(MAX_DELAY),
                history: [0.0; MAX_DELAY + 1],
            })
            .collect();
        Ok(Self {
            functions: ChannelFunctions::new(channels, model)?,
            samplers,
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            k: 0,
        })
    }

    /// The readings `m_k` at the state `x_k` (one entry a channel, the rest 0); the next
    /// call is instant `k + 1`.
    pub fn read<const N: usize>(&mut self, x: &[f64; N]) -> [f64; MAX_CHANNELS] {
        let c = self.functions.eval(x);
        let mut m = [0.0; MAX_CHANNELS];
        let k = self.k;
        for (i, s) in self.samplers.iter_mut().enumerate() {
            let mut v = c[i] + s.bias;
            if s.noise_sd > 0.0 {
                v += s.noise_sd * normal(&mut self.rng);
            }
            if s.quantum > 0.0 {
                v = s.quantum * (v / s.quantum).round();
            }
            let len = s.delay + 1;
            s.history[k % len] = v;
            m[i] = s.history[k.saturating_sub(s.delay) % len];
        }
        self.k += 1;
        m
    }

    /// Back to instant 0, the noise from its seed again.
    pub fn reset(&mut self) {
        self.k = 0;
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
    }
}

/// A standard normal draw by Box–Muller from two uniforms of 53 bits (`u₁ ∈ (0, 1]`). Written
/// here rather than taken from `rand_distr`, whose normal sampler (a ziggurat) would add a
/// dependency for one line and tie the sensors' noise to that crate's algorithm across
/// versions.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let unit = |r: &mut ChaCha8Rng| (r.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    let u1 = 1.0 - unit(rng);
    let u2 = unit(rng);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::ArmParams;

    fn arm() -> ModelSpec {
        crate::robust::arm_model(&ArmParams {
            b: 0.0,
            ..ArmParams::default()
        })
    }

    fn channel(of: &str, quantum: f64, delay: usize) -> Channel {
        Channel {
            name: "encoder".into(),
            of: of.into(),
            state: None,
            quantum,
            noise_sd: 0.0,
            bias: 0.0,
            delay,
            rate: None,
        }
    }

    /// The nearest count, and an expression of two states.
    #[test]
    fn quantizes_to_the_nearest_count() {
        let q = 0.1;
        let mut s = Sensors::new(
            &[channel("x1", q, 0), channel("x1 + x3", 0.0, 0)],
            &arm(),
            1,
        )
        .unwrap();
        let m = s.read(&[0.26, 0.0, 0.5, 0.0]);
        assert_eq!(m[0], q * 3.0);
        assert_eq!(m[1], 0.26 + 0.5);
        let m = s.read(&[-0.24, 0.0, 0.0, 0.0]);
        assert_eq!(m[0], q * -2.0);
    }

    /// A delay of 2 reads the sample of `k − 2`, and the first sample before.
    #[test]
    fn delays_whole_periods() {
        let mut s = Sensors::new(&[channel("x2", 0.0, 2)], &arm(), 1).unwrap();
        let read: Vec<f64> = (0..5)
            .map(|k| s.read(&[0.0, k as f64, 0.0, 0.0])[0])
            .collect();
        assert_eq!(read, [0.0, 0.0, 0.0, 1.0, 2.0]);
        s.reset();
        assert_eq!(s.read(&[0.0, 7.0, 0.0, 0.0])[0], 7.0);
    }

    /// Seeded noise of the stated size, the same sequence after a reset, another with another
    /// seed; the bias adds.
    #[test]
    fn noise_is_seeded_and_sized() {
        let mut c = channel("x1", 0.0, 0);
        (c.noise_sd, c.bias) = (2e-4, 1e-3);
        let mut s = Sensors::new(std::slice::from_ref(&c), &arm(), 7).unwrap();
        let draws: Vec<f64> = (0..20_000).map(|_| s.read(&[0.0; 4])[0] - 1e-3).collect();
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        let sd =
            (draws.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / draws.len() as f64).sqrt();
        assert!(mean.abs() < 5e-6, "{mean}");
        assert!((sd / 2e-4 - 1.0).abs() < 0.03, "{sd}");
        s.reset();
        assert_eq!(s.read(&[0.0; 4])[0] - 1e-3, draws[0]);
        let mut other = Sensors::new(&[c], &arm(), 8).unwrap();
        assert_ne!(other.read(&[0.0; 4])[0] - 1e-3, draws[0]);
    }
}
