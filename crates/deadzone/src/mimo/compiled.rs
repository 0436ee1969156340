//! The normal form of a square plant from native programs ([`CompiledNormalForm`]): the chain
//! of every channel `(h_i, g_j)` at the degree `ρ_i` traced once into one program in `f64`
//! ([`crate::lie`]'s `normal_form_program`, as [`crate::normal_form::Engine::compiled`] does
//! for one input), native code where it can be made. The values are those of
//! [`normal_form_into`](super::normal_form_into) over dual numbers, as the single-input
//! engine's compiled chain is that of its dual numbers.

use crate::expr::Program;
use crate::lie::normal_form_program;

use super::plant::{Channel, SquarePlant};

/// One program per channel: row `i` (output), column `j` (input), `m²` in all.
#[derive(Debug, Clone)]
pub struct CompiledNormalForm {
    rho: Vec<usize>,
    programs: Vec<Program>,
}

impl CompiledNormalForm {
    /// The programs of `plant` at the degrees `rho` (one per output); `None` when a channel
    /// cannot be traced (an evaluation that branches on a value, a program too large, a
    /// degree out of range), and the caller evaluates over dual numbers.
    pub fn new<P: SquarePlant<N, M>, const N: usize, const M: usize>(
        plant: &P,
        rho: &[usize],
    ) -> Option<Self> {
        let m = rho.len();
        let mut programs = Vec::with_capacity(m * m);
        for (i, &r) in rho.iter().enumerate() {
            // eval's buffer of 6N holds the fields_at(r) + 2N <= r + 3 + 2N outputs.
            if r > N {
                return None;
            }
            for j in 0..m {
                let mut p = normal_form_program(&Channel::<P, M>::new(plant, i, j), r)?;
                p.make_native();
                programs.push(p);
            }
        }
        Some(Self {
            rho: rho.to_vec(),
            programs,
        })
    }

    /// As [`normal_form_into`](super::normal_form_into) at the degrees the programs were made
    /// for: `ξ` stacked into `xi`, `b_i` into `b`, and `a(i, j, A_ij)`.
    #[inline]
    pub fn eval<const N: usize>(
        &self,
        x: &[f64; N],
        xi: &mut [f64],
        b: &mut [f64],
        mut a: impl FnMut(usize, usize, f64),
    ) {
        let m = self.rho.len();
        let mut start = 0;
        for (i, &r) in self.rho.iter().enumerate() {
            for j in 0..m {
                let mut rows = [[0.0; N]; 6];
                let out = rows.as_flattened_mut();
                self.programs[i * m + j].eval_f64(x, out);
                if j == 0 {
                    xi[start..start + r].copy_from_slice(&out[..r]);
                    b[i] = out[r];
                }
                a(i, j, out[r + 1]);
            }
            start += r;
        }
    }
}
