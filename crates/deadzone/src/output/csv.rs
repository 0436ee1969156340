//! Trajectories as CSV: `t,<states…>,<y>,zm1,w,v,<u>,dhat_plus,dhat_minus`, with the state,
//! output and input columns named as the scenario names them (`x1…xn`, `y`, `u` by
//! default), full precision (the shortest representation that parses back to the same
//! `f64`), optionally decimated.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::{AtomicFile, OutputError};
use crate::signals::Signals;
use crate::trajectory::Trajectory;

/// The CSV header: `t`, the states by name ([`Signals::state_columns`]), the output, `zm1,w,v`,
/// the input, the estimates.
pub fn header(signals: &Signals) -> String {
    let mut h = String::from("t");
    for name in signals.state_columns() {
        h.push(',');
        h.push_str(&name);
    }
    h.push_str(&format!(
        ",{},zm1,w,v,{},dhat_plus,dhat_minus",
        signals.output.name, signals.input.name
    ));
    h
}

/// The stride of a run's CSV, in control instants, for a run of `steps = N` control periods
/// whose recording kept every `recorded`-th instant: `c = csv_every · j` with the smallest
/// whole `j ≥ 1` such that `⌊N / c⌋ ≤ csv_rows` (no limit for `csv_rows = 0`), rounded up
/// to a multiple of `recorded` (and still of `csv_every`: of their least common multiple). The CSV then holds the instants `0, c, 2c, …` and the last
/// one: at most `csv_rows + 2` rows.
pub fn stride(steps: usize, csv_every: usize, csv_rows: usize, recorded: usize) -> usize {
    let every = csv_every.max(1);
    let j = if csv_rows == 0 {
        1
    } else {
        steps.div_ceil(every.saturating_mul(csv_rows)).max(1)
    };
    let m = recorded.max(1);
    let gcd = |mut a: usize, mut b: usize| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let lcm = (every / gcd(every, m)).saturating_mul(m);
    every.saturating_mul(j).div_ceil(lcm).saturating_mul(lcm)
}

/// Writes every `every`-th row (rows `0, every, 2·every, …`, and always the last) to `w`.
/// Fails with [`std::io::ErrorKind::InvalidInput`] if `signals` does not name as many states
/// as the trajectory has.
pub fn write_csv(
    w: &mut impl Write,
    traj: &Trajectory,
    signals: &Signals,
    every: usize,
) -> std::io::Result<()> {
    if signals.states.len() != traj.x.len() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "{} state names for {} state columns",
                signals.states.len(),
                traj.x.len()
            ),
        ));
    }
    let every = every.max(1);
    writeln!(w, "{}", header(signals))?;
    let mut buf = crate::output::Shortest::new();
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
            traj.y[k],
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
pub fn save_csv(
    path: &Path,
    traj: &Trajectory,
    signals: &Signals,
    every: usize,
) -> Result<PathBuf, OutputError> {
    let mut f = AtomicFile::create(path)?;
    write_csv(f.writer(), traj, signals, every).map_err(|source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// About `csv_rows` rows, a multiple of `csv_every` and of the recording's stride;
    /// `csv_rows = 0` leaves `csv_every` alone.
    #[test]
    fn stride_sizes_the_csv_for_people() {
        assert_eq!(stride(72_000, 1, 10_000, 1), 8); // 9 001 rows
        assert_eq!(stride(72_000, 1, 0, 1), 1);
        assert_eq!(stride(72_000, 7, 0, 1), 7);
        assert_eq!(stride(1_800_000, 100, 10_000, 1), 200);
        assert_eq!(stride(5_000, 1, 10_000, 1), 1);
        assert_eq!(stride(0, 1, 10_000, 1), 1);
        // 1e8 steps recorded every 48th instant: 10 000 → 10 032, a multiple of 48.
        let c = stride(100_000_000, 1, 10_000, 48);
        assert_eq!((c, c % 48), (10_032, 0));
        for (n, e, r, m) in [
            (100_000_000, 3, 9_999, 47),
            (12_345, 10, 7, 1),
            (99, 1, 2, 1),
        ] {
            let c = stride(n, e, r, m);
            assert!(
                c.is_multiple_of(e) && c.is_multiple_of(m) && n / c <= r,
                "{n} {e} {r} {m}: {c}"
            );
        }
    }

    #[test]
    fn round_trips_and_decimates() {
        let mut t = Trajectory::with_capacity(2, 1, 0.1, 5);
        for k in 0..5 {
            t.t.push(k as f64 * 0.1);
            t.x[0].push(1.0 / 3.0 + k as f64);
            t.x[1].push(-2.5e-300);
            t.y.push(7.0 + k as f64);
            t.zm1.push(0.0);
            t.w.push(1e17);
            t.v.push(f64::MIN_POSITIVE);
            t.u.push(-0.0);
            t.dhat[0].push(0.2);
            t.dhat[1].push(0.1 + 0.2);
        }
        let mut out = Vec::new();
        let mut names = Signals::unnamed(2);
        names.states[1].name = "omega".into();
        names.output.name = "level".into();
        write_csv(&mut out, &t, &names, 3).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(lines[0], "t,x1,omega,level,zm1,w,v,u,dhat_plus,dhat_minus");
        assert_eq!(lines.len(), 1 + 3); // rows 0, 3, 4
        let row: Vec<f64> = lines[2].split(',').map(|s| s.parse().unwrap()).collect();
        assert_eq!(row[0], t.t[3]);
        assert_eq!(row[1], t.x[0][3]);
        assert_eq!(row[2], -2.5e-300);
        assert_eq!(row[3], 10.0);
        assert_eq!(row[9], 0.1 + 0.2);
    }
}
