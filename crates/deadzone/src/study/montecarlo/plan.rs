//! The jobs of a Monte Carlo study: the values of draw `k` ([`draw`], a ChaCha8 generator
//! seeded with `seed` on stream `k`), and the runs of every draw with the true plant and
//! widths drawn and the controller of the nominal design ([`plan`](plan()),
//! [`plan_shard`]).

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::scenario::studies::{Distribution, MonteCarloSpec};
use crate::scenario::{FieldPath, Reason, RunSpec, Scenario, ScenarioError, SpecError, Variable};
use crate::study::job::{runs_with, Job};
use crate::study::shard::Shard;

/// A uniform `f64` in `[0, 1)` from 53 random bits.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The values of draw `k`: one per `vary` entry, in order.
pub fn draw(spec: &MonteCarloSpec, k: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    rng.set_stream(k as u64);
    spec.vary
        .iter()
        .map(|v| match v.distribution {
            Distribution::Uniform([lo, hi]) => lo + (hi - lo) * unit(&mut rng),
            Distribution::Normal(n) => loop {
                // Box–Muller; 1 − u ∈ (0, 1] keeps the logarithm finite.
                let (u1, u2) = (1.0 - unit(&mut rng), unit(&mut rng));
                let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
                let x = n.mean + n.sd * z;
                if (n.min..=n.max).contains(&x) {
                    break x;
                }
            },
        })
        .collect()
}

/// The runs of a Monte Carlo study: draw `k` runs every case and condition, with the true
/// plant and widths drawn and the controller designed for the nominal scenario.
pub fn plan(s: &Scenario) -> Result<Vec<Job>, ScenarioError> {
    plan_shard(s, Shard::ALL)
}

/// The jobs of `shard` only, as [`plan`] plans them (the same indices, values and specs):
/// a draw is resolved into its runs only when one of them belongs to the shard, so each of
/// the shards of a large study (`--shard i/N`) sets up about `1/N` of the runs instead of
/// every one. The checks of the whole study (the `[montecarlo]` table, every `vary` field)
/// are made in every shard.
pub fn plan_shard(s: &Scenario, shard: Shard) -> Result<Vec<Job>, ScenarioError> {
    let mc = s
        .montecarlo
        .as_ref()
        .ok_or_else(|| ScenarioError::Invalid {
            field: FieldPath::new("montecarlo"),
            reason: "declare a [montecarlo] table with [[montecarlo.vary]] entries".into(),
        })?;
    mc.check()?;
    let mut nominal = s.clone();
    nominal.montecarlo = None;
    let base = nominal.runs()?;
    // Every field is resolved once (an offset of `[truth]` is added, and names a parameter).
    let variables: Vec<Variable> = mc
        .vary
        .iter()
        .enumerate()
        .map(|(i, v)| {
            Variable::resolve(&nominal, &v.field).map_err(|e| ScenarioError::Invalid {
                field: FieldPath::new("montecarlo")
                    .key("vary")
                    .index(i)
                    .key("field"),
                reason: Reason::Other(e.to_string()),
            })
        })
        .collect::<Result<_, _>>()?;
    let per = base.len();
    let mut jobs = Vec::with_capacity((mc.runs * per).div_ceil(shard.count));
    for k in 0..mc.runs {
        if !(0..per).any(|j| shard.owns(k * per + j)) {
            continue;
        }
        let x = draw(mc, k);
        let specs = runs_with(&nominal, &variables, &x);
        let values: Vec<(String, f64)> = mc.vary.iter().map(|v| v.field.clone()).zip(x).collect();
        for j in (0..per).filter(|j| shard.owns(k * per + j)) {
            let spec = specs
                .as_ref()
                .map_err(Clone::clone)
                .and_then(|v| with_nominal_design(&v[j], &base[j], k).map_err(|e| e.to_string()));
            jobs.push(Job {
                index: k * per + j,
                values: values.clone(),
                spec,
                labels: (base[j].case().to_string(), base[j].condition),
            });
        }
    }
    Ok(jobs)
}

/// The drawn run `k` with the controller of the nominal run: its whole design (gains,
/// reference model, compensator, linearization) and the plant it is designed for (the
/// scenario's plant; with `[truth]` the nominal plant, not the truth) for the linearizing
/// law. The noise of its sensors, if it has any, is seeded with `[sensors] seed + k`
/// (wrapping), so every draw has its own noise.
fn with_nominal_design(drawn: &RunSpec, nominal: &RunSpec, k: usize) -> Result<RunSpec, SpecError> {
    let mut parts = drawn.clone().into_parts();
    if !parts.sensing.channels.is_empty() {
        parts.sensing.seed = parts.sensing.seed.wrapping_add(k as u64);
    }
    parts.design = nominal.design.clone();
    parts.nominal = Some(nominal.nominal_plant().clone());
    RunSpec::new(parts)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::scenario::studies::{Normal, Vary};
    use crate::scenario::Condition;

    pub(in crate::study::montecarlo) fn spec() -> MonteCarloSpec {
        MonteCarloSpec {
            runs: 10,
            seed: 7,
            converged_within: 0.05,
            keep_worst: 1,
            vary: vec![
                Vary {
                    field: "deadzone.d_plus".into(),
                    distribution: Distribution::Uniform([0.1, 0.3]),
                },
                Vary {
                    field: "plant.I".into(),
                    distribution: Distribution::Normal(Normal {
                        mean: 1.5,
                        sd: 0.1,
                        min: 1.4,
                        max: 1.6,
                    }),
                },
            ],
        }
    }

    #[test]
    fn draws_are_reproducible_and_in_range() {
        let s = spec();
        for k in 0..200 {
            let a = draw(&s, k);
            assert_eq!(a, draw(&s, k));
            assert!((0.1..0.3).contains(&a[0]) && (1.4..=1.6).contains(&a[1]));
        }
        assert_ne!(draw(&s, 0), draw(&s, 1));
    }

    #[test]
    fn design_fields_cannot_be_drawn() {
        let mut s = spec();
        s.vary[0].field = "design.lambda".into();
        assert!(s
            .check()
            .unwrap_err()
            .to_string()
            .contains("montecarlo.vary[0].field"));
    }

    /// A shard's plan is the whole plan's jobs of that shard, index, values, labels and spec
    /// alike, for shard counts that do and do not divide the number of jobs (2 cases × 2
    /// conditions × 5 draws); a bad study is refused by every shard.
    #[test]
    fn a_shard_plans_exactly_its_jobs_of_the_whole_plan() {
        let mut s = Scenario::main();
        s.condition = vec![Condition::Dz, Condition::Dzcomp];
        s.montecarlo = Some(MonteCarloSpec { runs: 5, ..spec() });
        let whole = plan(&s).unwrap();
        assert_eq!(whole.len(), 20);
        for count in [1, 3, 4, 7, 16, 40] {
            let mut seen = 0;
            for index in 0..count {
                let shard = Shard { index, count };
                let mine = plan_shard(&s, shard).unwrap();
                let expected: Vec<&Job> = whole.iter().filter(|j| shard.owns(j.index)).collect();
                assert_eq!(mine.len(), expected.len(), "shard {index}/{count}");
                for (a, b) in mine.iter().zip(expected) {
                    assert_eq!(a.index, b.index);
                    assert_eq!(a.values, b.values);
                    assert_eq!(a.labels, b.labels);
                    assert_eq!(a.spec, b.spec, "job {}", a.index);
                }
                seen += mine.len();
            }
            assert_eq!(
                seen,
                whole.len(),
                "every job in exactly one of {count} shards"
            );
        }
        s.montecarlo.as_mut().unwrap().vary[0].field = "plant.nonsense".into();
        let shard = Shard {
            index: 5,
            count: 16,
        };
        assert!(plan_shard(&s, shard).is_err());
    }
}
