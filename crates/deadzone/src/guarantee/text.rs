//! The guarantee as `deadzone analyze` and `deadzone run` print it: one quantity a line,
//! 6 significant digits ([`crate::format::number`]), then the assumptions and the advice.

use std::fmt;

use super::Guarantee;
use crate::format::number;
use crate::scenario::MembershipKind;

impl fmt::Display for Guarantee {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let l = &self.lyapunov;
        writeln!(
            f,
            "Theorem 1 (docs/theorem.md), adaptive compensator of dzcomp:"
        )?;
        writeln!(
            f,
            "  alpha over the region   {} .. {}, sup |alpha| = {} ({})",
            number(self.alpha_range.0),
            number(self.alpha_range.1),
            number(self.alpha_sup),
            self.sampling
        )?;
        writeln!(
            f,
            "  Q_min                   {} (Q = -(P Ac + Ac' P)/2), |Pb| = {}, lambda(P) = {} .. {}",
            number(l.q_min),
            number(l.pb_norm),
            number(l.p_min),
            number(l.p_max)
        )?;
        writeln!(
            f,
            "  gamma, k_e              {}, {}",
            number(self.gamma),
            number(self.k_e)
        )?;
        writeln!(
            f,
            "  d_M                     {} = |[{}, {}]| ({})",
            number(self.d_m),
            number(self.d_max[0]),
            number(self.d_max[1]),
            self.d_source.name()
        )?;
        let kind = match self.membership.0 {
            MembershipKind::Crisp => "crisp memberships".to_string(),
            MembershipKind::Tanh => {
                format!("tanh memberships, epsilon = {}", number(self.membership.1))
            }
        };
        writeln!(
            f,
            "  delta_M, eps_M          {}, {} ({kind})",
            number(self.mismatch.delta_m),
            number(self.mismatch.eps_m)
        )?;
        match &self.radii {
            Err(why) => writeln!(f, "  no bound: {why}")?,
            Ok(r) => {
                writeln!(
                    f,
                    "  k = k_e/(sup|alpha| |Pb|) {}, c0 = k d_M + delta_M = {}",
                    number(r.k),
                    number(r.c0)
                )?;
                writeln!(f, "  bound |z~| <= B_z       {} (41), (43)", number(r.b_z))?;
                writeln!(f, "  bound |d~| <= B_d       {} (42)", number(r.b_d))?;
                writeln!(
                    f,
                    "  ultimate |z~| <= B_inf  {} (level set of V)",
                    number(r.b_inf)
                )?;
            }
        }
        if let Some(s) = &self.sensitivity {
            writeln!(
                f,
                "  dB_z/dk_e {}, dB_d/dk_e {}, dB_inf/dk_e {}, dB_z/dgamma 0, dB_inf/dgamma {}",
                number(s.dbz_dke),
                number(s.dbd_dke),
                number(s.dbinf_dke),
                number(s.dbinf_dgamma)
            )?;
            writeln!(
                f,
                "  to tighten: {}",
                advice(self.k_e, s.k_e_best, s.dbz_dke)
            )?;
        }
        writeln!(f, "  assumptions:")?;
        for a in &self.assumptions {
            let mark = match a.holds {
                Some(true) => "holds  ",
                Some(false) => "FAILS  ",
                None => "approx.",
            };
            writeln!(f, "    [{mark}] {}: {}", a.name, a.detail)?;
        }
        write!(
            f,
            "  measured after the transient: t >= {} of the horizon",
            number(self.transient)
        )
    }
}

/// What change of `k_e` tightens `B_z` (`B_d` shrinks with any increase of `k_e`; `Γ` does
/// not enter the radii, a larger `γ` shrinks the ultimate bound).
fn advice(k_e: f64, best: f64, slope: f64) -> String {
    let way = if slope > 0.0 {
        "lower k_e towards"
    } else {
        "raise k_e towards"
    };
    format!(
        "{way} {} from {} (the k_e minimizing B_z is sup|alpha| |Pb| delta_M / d_M); a larger k_e always shrinks B_d, a larger gamma the ultimate bound",
        number(best),
        number(k_e)
    )
}
