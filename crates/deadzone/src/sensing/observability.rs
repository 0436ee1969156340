//! Whether the channels of `[sensors]` determine the state (docs/sensing.md,
//! "Observability"): the rank of the observability matrix over the analysis region.

use nalgebra::DMatrix;

use super::channels::ChannelFunctions;
use crate::analysis::halton_box;
use crate::lie::{lie_f_jacobian, ScalarField};
use crate::plant::ControlAffine;
use crate::scalar::Scalar;

/// The observability of a plant from its channels at the sampled points of a region.
#[derive(Debug, Clone, PartialEq)]
pub struct Observability {
    /// The plant's number of states `n`.
    pub n: usize,
    /// The largest rank of `O(x)` over the points (`n`: observable there).
    pub rank: usize,
    /// The points sampled.
    pub points: usize,
    /// The states no row of `O(x)` depends on at any point: no channel, nor any of its
    /// derivatives along the drift, sees them.
    pub unseen: Vec<usize>,
    /// The points where `O(x)` is not finite (a channel or the drift overflows there): not
    /// ranked.
    pub not_finite: usize,
}

impl Observability {
    /// Whether `O(x)` has full rank at one point at least (local weak observability there,
    /// and generically on the region).
    pub fn observable(&self) -> bool {
        self.rank == self.n
    }
}

/// The observability matrix `O(x) = [∇(L_f^k c_i)(x)]`, `k = 0 … n−1` over every channel
/// `c_i` of `functions` (the drift's derivatives: the rank condition of local weak
/// observability with the input held at 0), ranked by its singular values (relative
/// tolerance `1e-9`) at `samples` Halton points of the box `[lo, hi]` and at its centre, for
/// the nominal plant `plant` of `n` states.
pub fn observability<P: ControlAffine<N>, const N: usize>(
    plant: &P,
    functions: &ChannelFunctions,
    lo: &[f64],
    hi: &[f64],
    samples: usize,
) -> Observability {
    let centre: Vec<f64> = lo.iter().zip(hi).map(|(l, h)| 0.5 * (l + h)).collect();
    let mut points = halton_box(lo, hi, samples);
    points.push(centre);
    over(plant, functions, plant.n(), &points)
}

/// Channel `index` of `functions` as a scalar field.
struct ChannelField<'a> {
    functions: &'a ChannelFunctions,
    index: usize,
}

impl<const N: usize> ScalarField<N> for ChannelField<'_> {
    fn eval<D: Scalar>(&self, x: &[D; N]) -> D {
        self.functions.eval(x)[self.index]
    }
}

fn over<P: ControlAffine<N>, const N: usize>(
    plant: &P,
    functions: &ChannelFunctions,
    n: usize,
    points: &[Vec<f64>],
) -> Observability {
    let (mut rank, mut not_finite) = (0, 0);
    let mut seen = vec![false; n];
    for p in points {
        let mut x = [0.0; N];
        x[..n].copy_from_slice(&p[..n]);
        let mut rows = Vec::new();
        for index in 0..functions.count() {
            let field = ChannelField { functions, index };
            rows.extend(lie_f_jacobian(plant, &field, &x, n - 1));
        }
        let o = DMatrix::from_fn(rows.len(), n, |i, j| rows[i][j]);
        if o.iter().any(|v| !v.is_finite()) {
            // The singular values of a matrix with an infinite or NaN entry are not defined
            // (nalgebra's SVD panics on them).
            not_finite += 1;
            continue;
        }
        for (j, s) in seen.iter_mut().enumerate() {
            *s |= o.column(j).iter().any(|v| *v != 0.0);
        }
        let sv = o.singular_values();
        let largest = sv.iter().copied().fold(0.0, f64::max);
        let r = sv
            .iter()
            .filter(|s| **s > 1e-9 * largest && largest > 0.0)
            .count();
        rank = rank.max(r);
        if rank == n {
            break;
        }
    }
    Observability {
        n,
        rank,
        points: points.len(),
        unseen: (0..n).filter(|j| !seen[*j]).collect(),
        not_finite,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{ArmParams, FlexArm};
    use crate::robust::arm_model;
    use crate::sensing::spec::Channel;

    fn channel(of: &str) -> Channel {
        Channel {
            name: "encoder".into(),
            of: of.into(),
            state: None,
            quantum: 0.0,
            noise_sd: 0.0,
            bias: 0.0,
            delay: 0,
            rate: None,
        }
    }

    /// The link angle sees the whole arm; a channel that overflows everywhere gives no rank
    /// (and no panic in the singular value decomposition), and says so.
    #[test]
    fn ranks_finite_matrices_and_counts_the_others() {
        let p = ArmParams::paper(0.0);
        let arm = FlexArm::new(p).unwrap();
        let rank = |of: &str| {
            let functions = ChannelFunctions::new(&[channel(of)], &arm_model(&p)).unwrap();
            observability(&arm, &functions, &[-1.0; 4], &[1.0; 4], 8)
        };
        let link = rank("x1");
        assert!(link.observable() && link.not_finite == 0 && link.unseen.is_empty());
        let overflow = rank("x1 * 1e300 * 1e300");
        assert_eq!((overflow.rank, overflow.not_finite), (0, overflow.points));
    }
}
