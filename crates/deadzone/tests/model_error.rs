//! Model error as a study input (`[truth]`): the true plant differs from the nominal plant,
//! the controller does not see it, and studies sweep and draw it; error profiles and their
//! percentile bands survive resume.

use std::path::PathBuf;

use deadzone::recording::Recording;
use deadzone::run::{execute, RunOptions};
use deadzone::scenario::{PlantSpec, RunParts, RunSpec, Scenario};
use deadzone::study::{montecarlo, sweep, Shard, Start, StudyFolder, StudyKind};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dz-model-error-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn with_truth(base: &str, truth: &str) -> Scenario {
    Scenario::from_toml(&format!("{base}\n{truth}")).unwrap()
}

const ARM: &str = "name = \"t\"\nhorizon = 18.0";

const TRUTH: &str =
    "[truth]\nscale = 2.0\n[truth.rel]\nI = 0.05\nke = -0.03\n[truth.abs]\nb = 0.01";

/// The bits of a run's output.
fn bits(spec: &RunSpec) -> Vec<u64> {
    let o = execute(spec, Recording::default(), &RunOptions::default()).unwrap();
    assert!(o.failure.is_none(), "{:?}", o.failure);
    o.trajectory
        .y
        .iter()
        .chain(&o.trajectory.u)
        .map(|v| v.to_bits())
        .collect()
}

/// A run with `[truth]` is the nominal design run on the true plant: the same spec as one
/// built by hand from the nominal run with `plant` the truth and `nominal` the nominal plant,
/// and the same trajectory; the design is the nominal one, and the trajectory differs from
/// the nominal run's.
#[test]
fn truth_is_the_plant_and_the_controller_keeps_the_nominal_one() {
    let nominal = Scenario::from_toml(ARM).unwrap().runs().unwrap();
    let truth = with_truth(ARM, TRUTH).runs().unwrap();
    assert_eq!(nominal.len(), 6);
    for (n, t) in nominal.iter().zip(&truth) {
        let PlantSpec::Arm { case, params } = n.plant.clone() else {
            panic!("an arm")
        };
        let mut p = params;
        p.i = 1.5 * (1.0 + 2.0 * 0.05);
        p.ke = 10.0 * (1.0 + 2.0 * -0.03);
        p.b += 2.0 * 0.01;
        let mut parts: RunParts = n.clone().into_parts();
        parts.nominal = Some(parts.plant.clone());
        parts.plant = PlantSpec::Arm { case, params: p };
        let hand = RunSpec::new(parts).unwrap();
        assert_eq!(*t, hand, "{}", n.stem());
        assert_eq!(t.design, n.design, "the design sees the truth");
        assert_eq!(t.nominal_plant(), &n.plant);
        // The JSON of the run names both plants.
        let json = serde_json::to_string(t).unwrap();
        assert!(json.contains("nominal_plant"), "{json}");
    }
    // Running them: the hand-built spec gives the same bits, the nominal run other bits.
    for j in [2, 5] {
        let b = bits(&truth[j]);
        let mut parts = nominal[j].clone().into_parts();
        parts.nominal = Some(parts.plant.clone());
        parts.plant = truth[j].plant.clone();
        assert_eq!(bits(&RunSpec::new(parts).unwrap()), b);
        assert_ne!(
            bits(&nominal[j]),
            b,
            "{}: the truth changes nothing",
            truth[j].stem()
        );
    }
}

/// `scale = 0` (or no offsets) is the run without `[truth]`, bit for bit, spec and all.
#[test]
fn scale_zero_is_the_nominal_run_bit_for_bit() {
    let nominal = Scenario::from_toml(ARM).unwrap().runs().unwrap();
    let zero = with_truth(ARM, &TRUTH.replace("scale = 2.0", "scale = 0.0"))
        .runs()
        .unwrap();
    assert_eq!(zero, nominal);
    assert!(zero.iter().all(|r| r.nominal.is_none()));
    assert_eq!(bits(&zero[2]), bits(&nominal[2]));
    let empty = with_truth(ARM, "[truth]\nscale = 3.0").runs().unwrap();
    assert_eq!(empty, nominal);
}

/// A text plant: the truth changes `model.params`, the controller keeps the nominal ones.
#[test]
fn text_plant_truth_changes_its_parameters() {
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc_motor_inductance.toml"
    ))
    .unwrap()
    .replace("horizon = 24.0", "horizon = 2.0");
    let nominal = Scenario::from_toml(&base).unwrap().runs().unwrap();
    let truth = with_truth(&base, "[truth]\n[truth.rel]\nR = 0.05\nLa = -0.05")
        .runs()
        .unwrap();
    for (n, t) in nominal.iter().zip(&truth) {
        let (PlantSpec::Model(tm), PlantSpec::Model(nm)) = (&t.plant, t.nominal_plant()) else {
            panic!("models")
        };
        assert_eq!(tm.params["R"], 2.0 * 1.05);
        assert_eq!(tm.params["La"], 0.01 * 0.95);
        assert_eq!(tm.params["J"], 0.01);
        assert_eq!(
            nm,
            match &n.plant {
                PlantSpec::Model(m) => m,
                _ => unreachable!(),
            }
        );
        assert_eq!(t.design, n.design);
    }
    assert_ne!(bits(&truth[0]), bits(&nominal[0]));
}

/// Each bad field is named, with the value and the reason, by `runs` and by the studies.
#[test]
fn bad_fields_are_named() {
    let err = |truth: &str| with_truth(ARM, truth).runs().unwrap_err().to_string();
    let e = err("[truth.rel]\nQ = 0.1");
    assert!(
        e.contains("truth.rel.Q") && e.contains("M, g, L, I, J, ke, b"),
        "{e}"
    );
    let e = err("[truth.rel]\nI = -1.5");
    assert!(
        e.contains("truth.rel.I") && e.contains("> 0") && e.contains("physical"),
        "{e}"
    );
    let e = err("[truth.abs]\nJ = -0.3");
    assert!(e.contains("truth.abs.J") && e.contains("> 0"), "{e}");
    let e = err("[truth]\nscale = -1.0\n[truth.rel]\nI = 0.1");
    assert!(e.contains("truth.scale"), "{e}");
    let e = Scenario::from_toml("[truth]\nsize = 1.0")
        .unwrap_err()
        .to_string();
    assert!(e.contains("size") && e.contains("scale"), "{e}");
    // A study that draws an offset of no parameter.
    let mc = "[montecarlo]\nruns = 2\n[[montecarlo.vary]]\nfield = \"truth.rel.Iz\"\nuniform = [-0.05, 0.05]";
    let e = montecarlo::plan(&Scenario::from_toml(&format!("{ARM}\n{mc}")).unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("montecarlo.vary[0].field") && e.contains("truth.rel.Iz"),
        "{e}"
    );
    let sw = "[[sweep]]\nfield = \"truth.abs.kk\"\nvalues = [0.0, 1.0]";
    let e = sweep::plan(&Scenario::from_toml(&format!("{ARM}\n{sw}")).unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("sweep[0].field") && e.contains("truth.abs.kk"),
        "{e}"
    );
}

/// Monte Carlo draws the truth's offsets: the true plant is the drawn one, the controller
/// the nominal design and plant of every run.
#[test]
fn monte_carlo_draws_the_truth() {
    let s = Scenario::from_toml(&format!(
        "{ARM}\ncase = \"flexdamp\"\ncondition = \"dzcomp\"\n[montecarlo]\nruns = 3\nseed = 4\n\
         [[montecarlo.vary]]\nfield = \"truth.rel.I\"\nuniform = [-0.05, 0.05]\n\
         [[montecarlo.vary]]\nfield = \"truth.rel.b\"\nuniform = [-0.05, 0.05]"
    ))
    .unwrap();
    let base = Scenario::from_toml(&format!(
        "{ARM}\ncase = \"flexdamp\"\ncondition = \"dzcomp\""
    ))
    .unwrap()
    .runs()
    .unwrap()
    .remove(0);
    let jobs = montecarlo::plan(&s).unwrap();
    assert_eq!(jobs.len(), 3);
    for job in &jobs {
        let spec = job.spec.as_ref().unwrap();
        let (ri, rb) = (job.values[0].1, job.values[1].1);
        assert!(ri.abs() <= 0.05 && rb.abs() <= 0.05 && ri != 0.0);
        let PlantSpec::Arm { params, .. } = &spec.plant else {
            panic!("an arm")
        };
        assert_eq!(params.i, 1.5 * (1.0 + ri));
        assert_eq!(params.b, 0.07 * (1.0 + rb));
        assert_eq!(spec.nominal_plant(), &base.plant);
        assert_eq!(spec.design, base.design);
    }
    // With a [truth] in the file too, the controller keeps the nominal plant, not the truth.
    let s2 = Scenario::from_toml(&format!("{}\n[truth.abs]\nJ = 0.01", s.to_toml())).unwrap();
    for job in montecarlo::plan(&s2).unwrap() {
        let spec = job.spec.unwrap();
        assert_eq!(spec.nominal_plant(), &base.plant);
        let PlantSpec::Arm { params, .. } = &spec.plant else {
            panic!("an arm")
        };
        assert_eq!(params.j, 0.2 + 0.01);
    }
}

/// A sweep over the size of the model error keeps one design at every point.
#[test]
fn sweep_over_the_size_keeps_the_design() {
    let s = with_truth(
        &format!("{ARM}\ncase = \"flex\"\ncondition = \"dz\""),
        "[truth.rel]\nI = 1.0\n[[sweep]]\nfield = \"truth.scale\"\nvalues = [0.0, 0.01, 0.1]",
    );
    let jobs = sweep::plan(&s).unwrap();
    let specs: Vec<&RunSpec> = jobs.iter().map(|j| j.spec.as_ref().unwrap()).collect();
    assert_eq!(specs.len(), 3);
    assert!(specs[0].nominal.is_none());
    for (spec, scale) in specs.iter().zip([0.0, 0.01, 0.1]) {
        assert_eq!(spec.design, specs[0].design);
        let PlantSpec::Arm { params, .. } = &spec.plant else {
            panic!("an arm")
        };
        assert_eq!(params.i, 1.5 * (1.0 + scale));
    }
}

/// An interrupted study resumed gives the same records, profiles and bands as one run whole;
/// every completed run's record carries its profile.
#[test]
fn resumed_study_gives_the_same_bands() {
    let s = Scenario::from_toml(
        "name = \"t\"\nhorizon = 4.0\ncase = \"flex\"\ncondition = [\"dz\", \"dzcomp\"]\n\
         [montecarlo]\nruns = 6\nseed = 2\nkeep_worst = 0\n\
         [[montecarlo.vary]]\nfield = \"truth.rel.ke\"\nuniform = [-0.05, 0.05]\n\
         [[montecarlo.vary]]\nfield = \"deadzone.d_plus\"\nuniform = [0.1, 0.3]",
    )
    .unwrap();
    let jobs = montecarlo::plan(&s).unwrap();
    let (full, part) = (tmp("full"), tmp("part"));
    let open = |d: &PathBuf, start| StudyFolder::open(d, StudyKind::MonteCarlo, &s, start).unwrap();
    let all = open(&full, Start::Fresh)
        .run_jobs(&jobs, Shard::ALL, &|_| {})
        .unwrap();
    assert!(all
        .iter()
        .all(|r| r.profile.as_ref().is_some_and(|p| p.rms.len() == 100)));
    montecarlo::write(&full, &s, &all).unwrap();
    // Interrupted after a third of the runs, then resumed.
    drop(open(&part, Start::Fresh).run_jobs(&jobs, Shard::parse("1/3").unwrap(), &|_| {}));
    let resumed = open(&part, Start::Resume)
        .run_jobs(&jobs, Shard::ALL, &|_| {})
        .unwrap();
    assert_eq!(resumed, all);
    montecarlo::write(&part, &s, &resumed).unwrap();
    let bands = std::fs::read_to_string(full.join("bands.csv")).unwrap();
    assert_eq!(
        bands,
        std::fs::read_to_string(part.join("bands.csv")).unwrap()
    );
    // A header and 100 bins of each of the two conditions.
    assert_eq!(bands.lines().count(), 1 + 2 * 100, "{bands}");
    assert!(bands.starts_with(
        "case,condition,bin,t_start,t_end,n,p5,p25,p50,p75,p95\nflex,dz,0,0.0,0.04,6,"
    ));
    // The median of bin 50 is that of the six runs' own values.
    let mut v: Vec<f64> = all
        .iter()
        .filter(|r| r.condition.name() == "dzcomp")
        .map(|r| r.profile.as_ref().unwrap().rms[50])
        .collect();
    v.sort_by(f64::total_cmp);
    let median = 0.5 * (v[2] + v[3]);
    let row = bands
        .lines()
        .find(|l| l.starts_with("flex,dzcomp,50,"))
        .unwrap();
    let p50: f64 = row.split(',').nth(8).unwrap().parse().unwrap();
    assert!((p50 - median).abs() <= 1e-12 * median, "{row} vs {median}");
    for d in [full, part] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// The example study files plan every run (no draw makes an invalid scenario), and each
/// draws or sweeps the truth: every run's true plant differs from its nominal one but for
/// the sweep's size 0.
#[test]
fn example_study_files_plan() {
    for name in [
        "model_error",
        "dc_motor_inductance_model_error",
        "maglev_model_error",
        "sweep_model_error",
    ] {
        let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let s = Scenario::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let jobs = if s.montecarlo.is_some() {
            montecarlo::plan(&s)
        } else {
            sweep::plan(&s)
        }
        .unwrap();
        assert!(jobs.len() >= 30, "{name}: {} jobs", jobs.len());
        for j in &jobs {
            let spec = j.spec.as_ref().unwrap_or_else(|e| panic!("{name}: {e}"));
            let nominal_point = j
                .values
                .iter()
                .any(|(f, v)| f == "truth.scale" && *v == 0.0);
            assert_eq!(
                spec.plant == *spec.nominal_plant(),
                nominal_point,
                "{name}: run {}",
                j.index
            );
        }
    }
}
