use super::*;

#[test]
fn defaults_are_main() {
    let s = Scenario::from_toml("").unwrap();
    assert_eq!(s, Scenario::main());
    let runs = s.runs().unwrap();
    assert_eq!(runs.len(), 6);
    let flex = &runs[2];
    assert_eq!((flex.case(), flex.condition), ("flex", Condition::Dzcomp));
    assert_eq!(flex.design.f, vec![625.0, 500.0, 150.0, 20.0]);
    assert_eq!(flex.design.pb, vec![125.0, 75.0, 15.0, 1.0]);
    assert_eq!(flex.design.gamma, 0.004500000000000001);
    assert_eq!(flex.design.k_e, 208.33333333333331);
    assert_eq!(flex.design.amp, 625.0);
    assert_eq!(flex.experiment.steps, 72_000);
    let damp = &runs[5];
    assert_eq!(damp.design.f, vec![125.0, 75.0, 15.0]);
    assert_eq!(damp.design.pb, vec![25.0, 10.0, 1.0]);
    assert_eq!(damp.design.gamma, 91.83673469387757);
    assert_eq!(damp.design.k_e, 0.29166666666666663);
    let b = |r: &RunSpec| match r.plant {
        PlantSpec::Arm { params, .. } => params.b,
        PlantSpec::Model(_) => unreachable!(),
    };
    assert_eq!(b(damp), 0.07);
    assert_eq!(b(&runs[0]), 0.0);
}

#[test]
fn paper_scenario() {
    let runs = Scenario::paper().runs().unwrap();
    assert_eq!(runs[0].experiment.steps, 1_800_000);
    assert_eq!(runs[0].design.amp, 1.0);
}

#[test]
fn round_trips_through_toml() {
    for s in [Scenario::main(), Scenario::paper()] {
        assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
    }
}

fn err(text: &str) -> String {
    match Scenario::from_toml(text).and_then(|s| s.runs()) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn errors_name_the_field() {
    assert!(err("[plant]\nI = -1.5").contains("plant.I"));
    assert!(err("[sim]\nts = 0.0").contains("sim.ts"));
    assert!(err("horizon = 71.5005").contains("sim.ts"));
    assert!(Scenario::from_toml("horizon = 71.5")
        .unwrap()
        .runs()
        .is_ok());
    assert!(err("horizon = 72.0005").contains("sim.ts"));
    let e = err("[plant]\ninertia = 1.0");
    assert!(e.contains("inertia") && e.contains("line 2"), "{e}");
    assert!(err("case = \"rigid\"").contains("case"));
    assert!(err("[flex]\nF = [1.0, 2.0]").contains("flex.F"));
    assert!(err("[flex]\nF = [-1.0, 2.0, 3.0, 4.0]").contains("flex.F"));
    assert!(err("[flexdamp]\nzm0 = [0.0]").contains("flexdamp.zm0"));
    assert!(err("[plant]\nb = 0.0\n").contains("plant.b"));
    assert!(err("[deadzone]\nd_plus = -0.2").contains("deadzone.d_plus"));
    assert!(err("[reference]\na = 1.0\namp = 2.0").contains("reference.amp"));
    assert!(err("x0 = [0.0, 0.0]").contains("x0"));
    assert!(err("horizon = 1e300\n[reference]\nperiod = 1e300").starts_with("horizon:"));
    assert!(err("[sim]\nsubsteps = 0").contains("sim.substeps"));
    assert!(err("condition = [\"dz\", \"dz\"]").contains("condition"));
    assert!(err("[flex]\ngamma = 0.0").contains("flex.gamma"));
    assert!(err("name = \"a/b\"").contains("name"));
}

/// An override replaces its own value only.
#[test]
fn f_override_keeps_the_recipes_pb() {
    let s = Scenario::from_toml("case = \"flex\"\n[flex]\nF = [81.0, 108.0, 54.0, 12.0]").unwrap();
    let r = &s.runs().unwrap()[0];
    assert_eq!(r.design.f, vec![81.0, 108.0, 54.0, 12.0]);
    assert_eq!(r.design.pb, vec![125.0, 75.0, 15.0, 1.0]);
    assert_eq!(r.design.amp, 81.0);
    let s = Scenario::from_toml(
        "case = \"flex\"\n[design]\nroute = \"lyapunov\"\n[flex]\nF = [81.0, 108.0, 54.0, 12.0]",
    )
    .unwrap();
    assert_ne!(s.runs().unwrap()[0].design.pb, vec![125.0, 75.0, 15.0, 1.0]);
}

#[test]
fn overrides_apply() {
    let s = Scenario::from_toml(
            "case = \"flexdamp\"\ncondition = \"dzcomp\"\n[flexdamp]\nF = [27.0, 27.0, 9.0]\nPb = [1.0, 2.0, 3.0]\ngamma = 5.0\nk_e = 0.0\nzm0 = [0.1, 0.0, 0.0]\n[reference]\nperiod = 6.0\namp = 3.0",
        )
        .unwrap();
    let r = &s.runs().unwrap()[0];
    assert_eq!(r.design.f, vec![27.0, 27.0, 9.0]);
    assert_eq!(r.design.pb, vec![1.0, 2.0, 3.0]);
    assert_eq!(
        (r.design.gamma, r.design.k_e, r.design.amp),
        (5.0, 0.0, 3.0)
    );
    assert_eq!(r.design.zm0, vec![0.1, 0.0, 0.0]);
}

/// `a` and `amp` exclude each other: one of them, or neither (then `a = 1`), parses; both is
/// refused when the file is read, naming the field.
#[test]
fn reference_amplitude_is_one_of_a_or_amp() {
    let amp = |text: &str| Scenario::from_toml(text).map(|s| s.reference.amplitude);
    assert_eq!(amp(""), Ok(Amplitude::OfOutput(1.0)));
    assert_eq!(
        amp("[reference]\nperiod = 6.0"),
        Ok(Amplitude::OfOutput(1.0))
    );
    assert_eq!(amp("[reference]\namp = 2.0"), Ok(Amplitude::OfInput(2.0)));
    assert_eq!(amp("[reference]\na = 0.5"), Ok(Amplitude::OfOutput(0.5)));
    let e = amp("[reference]\na = 1.0\namp = 2.0").unwrap_err();
    assert!(matches!(e, ScenarioError::Parse(_)), "{e:?}");
    assert!(e.to_string().contains("reference.amp") && e.to_string().contains("not both"));
}

/// A sweep axis is a list or a range, a drawn field one distribution: both is refused.
#[test]
fn exclusive_study_fields_are_refused_together() {
    let bad = [
        "[[sweep]]\nfield = \"design.p\"\nvalues = [1.0]\nfrom = 1.0\nto = 2.0\nsteps = 2",
        "[[sweep]]\nfield = \"design.p\"\nfrom = 1.0\nto = 2.0",
        "[[sweep]]\nfield = \"design.p\"\nvalues = [1.0]\nscale = \"log\"",
        "[montecarlo]\n[[montecarlo.vary]]\nfield = \"plant.I\"\nuniform = [1.0, 2.0]\nnormal = { mean = 1.5, sd = 0.1, min = 1.2, max = 1.8 }",
        "[montecarlo]\n[[montecarlo.vary]]\nfield = \"plant.I\"",
    ];
    for text in bad {
        let e = Scenario::from_toml(text).unwrap_err().to_string();
        assert!(
            e.contains("sweep axis") || e.contains("montecarlo.vary"),
            "{text}: {e}"
        );
    }
    let s = Scenario::from_toml(
        "[[sweep]]\nfield = \"design.p\"\nfrom = 1.0\nto = 4.0\nsteps = 3\nscale = \"log\"",
    )
    .unwrap();
    assert_eq!(s.sweep[0].values(0).unwrap(), vec![1.0, 2.0, 4.0]);
    assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
}

/// A start beyond `sim.state_bound` is a field error, not a run that stops at `t = 0`; a
/// name that is not ASCII is refused saying so; a file that is not UTF-8 is not text.
#[test]
fn a_start_beyond_the_bound_a_name_and_bytes_are_refused_by_field() {
    let mut s = Scenario::main();
    s.x0 = Some(vec![0.0, 0.0, 1e308, 0.0]);
    let e = s.runs().unwrap_err().to_string();
    assert!(
        e.starts_with("x0[2]: |1e308| exceeds sim.state_bound = 1e6"),
        "{e}"
    );
    let mut s = Scenario::main();
    s.name = "関節_θ".into();
    let e = s.runs().unwrap_err().to_string();
    assert!(e.starts_with("name: ") && e.contains("ASCII"), "{e}");
    let e = Scenario::from_bytes(b"name = \"caf\xe9\"").unwrap_err();
    assert_eq!(e, ScenarioError::NotText { offset: 11 });
    assert!(Scenario::from_bytes(b"name = \"cafe\"").is_ok());
}
