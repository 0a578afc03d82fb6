//! The ground-speed law's tune (issue 30): `examples/tune-speed-law.json`, the README's
//! tuned point, is a valid tune file whose objective prices field time, and the schema
//! `paddysim schema tune` prints takes it.
#![allow(clippy::unwrap_used)] // test helpers may panic: a panic is a failed test

mod common;
use common::{ok, run};
use serde_json::Value;
use sim::lab::tune::{MetricKind, TuneFile};

fn text() -> String {
    std::fs::read_to_string(format!(
        "{}/../examples/tune-speed-law.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

#[test]
fn the_speed_law_tune_file_prices_field_time_and_searches_the_law() {
    let file: TuneFile = scenarios::json::from_str(&text()).unwrap();
    file.validate().unwrap();
    assert_eq!(file.objective.metric, MetricKind::TrueMax);
    assert_eq!(file.objective.field_time.map(|t| t.weight_m), Some(0.7));
    assert!(file
        .params
        .iter()
        .all(|p| p.path.starts_with("controller.speed.")));
    let o = run(&["schema", "tune"]);
    ok(&o);
    let schema: Value = serde_json::from_slice(&o.stdout).unwrap();
    let v = jsonschema::validator_for(&schema).unwrap();
    let doc: Value = serde_json::from_str(&text()).unwrap();
    let errors: Vec<String> = v.iter_errors(&doc).map(|e| e.to_string()).collect();
    assert_eq!(errors, Vec::<String>::new());
}
