//! Trajectories as CSV: `t,x1,…,xn,zm1,w,v,u,dhat_plus,dhat_minus`, full precision (the
//! shortest representation that parses back to the same `f64`), optionally decimated.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::{AtomicFile, OutputError};
use crate::trajectory::Trajectory;

/// The CSV header for `n` states.
pub fn header(n: usize) -> String {
    let mut h = String::from("t");
    for i in 1..=n {
        h.push_str(&format!(",x{i}"));
    }
    h.push_str(",zm1,w,v,u,dhat_plus,dhat_minus");
    h
}

/// Writes every `every`-th row (rows `0, every, 2·every, …`, and always the last) to `w`.
pub fn write_csv(w: &mut impl Write, traj: &Trajectory, every: usize) -> std::io::Result<()> {
    let every = every.max(1);
    writeln!(w, "{}", header(traj.x.len()))?;
    let mut buf = ryu::Buffer::new();
    let mut line = Vec::with_capacity(512);
    let len = traj.len();
    let mut k = 0;
    while k < len {
        line.clear();
        let mut put = |v: f64, first: bool| {
            if !first {
                line.push(b',');
            }
            line.extend_from_slice(buf.format(v).as_bytes());
        };
        put(traj.t[k], true);
        for c in &traj.x {
            put(c[k], false);
        }
        for v in [
            traj.zm1[k],
            traj.w[k],
            traj.v[k],
            traj.u[k],
            traj.dhat[0][k],
            traj.dhat[1][k],
        ] {
            put(v, false);
        }
        line.push(b'\n');
        w.write_all(&line)?;
        k = if k + 1 == len {
            len
        } else {
            (k + every).min(len - 1)
        };
    }
    Ok(())
}

/// Writes the trajectory's CSV to `path` atomically.
pub fn save_csv(path: &Path, traj: &Trajectory, every: usize) -> Result<PathBuf, OutputError> {
    let mut f = AtomicFile::create(path)?;
    write_csv(f.writer(), traj, every).map_err(|source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_decimates() {
        let mut t = Trajectory::with_capacity(2, 1, 0.1, 5);
        for k in 0..5 {
            t.t.push(k as f64 * 0.1);
            t.x[0].push(1.0 / 3.0 + k as f64);
            t.x[1].push(-2.5e-300);
            t.zm1.push(0.0);
            t.w.push(1e17);
            t.v.push(f64::MIN_POSITIVE);
            t.u.push(-0.0);
            t.dhat[0].push(0.2);
            t.dhat[1].push(0.1 + 0.2);
        }
        let mut out = Vec::new();
        write_csv(&mut out, &t, 3).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(lines[0], "t,x1,x2,zm1,w,v,u,dhat_plus,dhat_minus");
        assert_eq!(lines.len(), 1 + 3); // rows 0, 3, 4
        let row: Vec<f64> = lines[2].split(',').map(|s| s.parse().unwrap()).collect();
        assert_eq!(row[0], t.t[3]);
        assert_eq!(row[1], t.x[0][3]);
        assert_eq!(row[2], -2.5e-300);
        assert_eq!(row[8], 0.1 + 0.2);
    }
}
