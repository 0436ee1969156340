//! The scenario files under `examples/` resolve to the same runs as the built-in scenarios.

use deadzone::scenario::Scenario;

fn load(name: &str) -> Scenario {
    let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

#[test]
fn main_file_is_the_main_scenario() {
    assert_eq!(
        load("main").runs().unwrap(),
        Scenario::main().runs().unwrap()
    );
}

#[test]
fn paper_file_is_the_paper_scenario() {
    assert_eq!(
        load("paper").runs().unwrap(),
        Scenario::paper().runs().unwrap()
    );
}
