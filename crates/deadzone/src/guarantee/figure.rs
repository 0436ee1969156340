//! The figure of a run beside Theorem 1: `‖z̃(t)‖` and `‖d̃(t)‖` of the rows it kept, with
//! the radii `B_z` (41) and `B_d` (42), on a log axis: `<case>_<condition>_theorem.{png,svg}`.

use std::path::{Path, PathBuf};

use super::RunTheorem;
use crate::format::number;
use crate::output::OutputError;
use crate::scenario::RunSpec;
use crate::theorem::TheoremMonitor;
use crate::trajectory::Trajectory;

/// Draws the figure of the run of `spec`, the rows `traj` it kept and its measurement `th`
/// into `dir`, if the theorem covers the run, it has a bound and at least two rows.
pub fn theorem_figure(
    dir: &Path,
    spec: &RunSpec,
    traj: &Trajectory,
    th: &RunTheorem,
) -> Result<Vec<PathBuf>, OutputError> {
    let (Some(b_z), Some(b_d)) = (th.b_z, th.b_d) else {
        return Ok(Vec::new());
    };
    if !th.covered || traj.len() < 2 {
        return Ok(Vec::new());
    }
    let d = if spec.condition.has_deadzone() {
        spec.d()
    } else {
        [0.0; 2]
    };
    let mon = TheoremMonitor::new(&spec.design.p, [spec.design.gamma; 2], d);
    let mut z = Vec::with_capacity(traj.len());
    let mut dt = Vec::with_capacity(traj.len());
    let mut zt = vec![0.0; traj.ztilde.len()];
    for k in 0..traj.len() {
        for (i, c) in traj.ztilde.iter().enumerate() {
            zt[i] = c[k];
        }
        let (zn, dn, _) = mon.values(&zt, [traj.dhat[0][k], traj.dhat[1][k]]);
        z.push(zn);
        dt.push(dn);
    }
    let bz = vec![b_z.0; traj.len()];
    let bd = vec![b_d.0; traj.len()];
    let (lz, ld) = (
        format!("B_z = {} (41): V decreases where |z~| > B_z", number(b_z.0)),
        format!("B_d = {} (42): V decreases where |d~| > B_d", number(b_d.0)),
    );
    let series: [(&str, &[f64], &[f64]); 4] = [
        (
            "|z~|, tracking error in normal-form coordinates",
            &traj.t,
            &z,
        ),
        ("|d~|, width error [units of u]", &traj.t, &dt),
        (&lz, &traj.t, &bz),
        (&ld, &traj.t, &bd),
    ];
    let title = format!(
        "{}: Theorem 1's radii and the run; after t = {} s max |z~| = {} ({} of B_z)",
        spec.stem(),
        number(th.t_after.0),
        number(th.z_max_after.0),
        th.ratio.map_or("-".into(), |r| number(r.0)),
    );
    crate::plot::log_line_plot(
        &dir.join(format!("{}_theorem", spec.stem())),
        &title,
        "t [s]",
        "|z~|, |d~| and their bounds (log scale)",
        &series,
    )
}
