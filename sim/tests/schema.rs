//! `paddysim schema`: the built-in scenarios, the bundled examples, the table's sweep and
//! the built-in tune file validate against the schemas the binary prints; files the
//! validation refuses are refused by the schema too where the range does not depend on
//! other fields, and every numeric field has a description with its unit and range.
#![allow(clippy::unwrap_used)]

mod common;
use common::{ok, run};
use serde_json::Value;

fn schema(kind: &str) -> jsonschema::Validator {
    let o = run(&["schema", kind]);
    ok(&o);
    let s: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["$schema"], "http://json-schema.org/draft-07/schema#");
    jsonschema::validator_for(&s).unwrap()
}

fn errors(v: &jsonschema::Validator, doc: &Value) -> Vec<String> {
    v.iter_errors(doc)
        .map(|e| format!("{}: {e}", e.instance_path()))
        .collect()
}

fn example(name: &str) -> Value {
    let path = format!("{}/../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn the_built_ins_and_examples_validate() {
    let scenario = schema("scenario");
    for (name, text) in scenarios::builtin::BUILTIN {
        let doc: Value = serde_json::from_str(text).unwrap();
        assert_eq!(
            errors(&scenario, &doc),
            Vec::<String>::new(),
            "built-in {name}"
        );
        let full = run(&["scenarios", "show", name]);
        ok(&full);
        let doc: Value = serde_json::from_slice(&full.stdout).unwrap();
        assert_eq!(
            errors(&scenario, &doc),
            Vec::<String>::new(),
            "{name} in full"
        );
    }
    for name in ["circle-20deg.json", "tow-0.7.json"] {
        assert_eq!(
            errors(&scenario, &example(name)),
            Vec::<String>::new(),
            "{name}"
        );
    }
    let sweep = schema("sweep");
    assert_eq!(
        errors(&sweep, &example("kp-kd-sweep.json")),
        Vec::<String>::new()
    );
    let table: Value = serde_json::from_str(scenarios::builtin::TABLE1_SWEEP).unwrap();
    assert_eq!(errors(&sweep, &table), Vec::<String>::new());
    let tune = schema("tune");
    let t: Value = serde_json::from_str(scenarios::builtin::TUNE).unwrap();
    assert_eq!(errors(&tune, &t), Vec::<String>::new());
    let compare = schema("compare");
    for name in ["compare-laws.json", "compare-presets.json"] {
        assert_eq!(
            errors(&compare, &example(name)),
            Vec::<String>::new(),
            "{name}"
        );
    }
    // A misspelt field is refused, as `paddysim compare` refuses it.
    let mut bad = example("compare-laws.json");
    bad["referense"] = Value::from("pid");
    assert!(!compare.is_valid(&bad));
}

#[test]
fn what_validation_refuses_the_schema_refuses() {
    let scenario = schema("scenario");
    for bad in [
        r#"{"run": {"sped_mps": 1}}"#,
        r#"{"run": {"speed_mps": 5.5}}"#,
        r#"{"controller": {"guidance": {"kp": -1}}}"#,
        r#"{"controller": {"gps": {"fixed_sigma_m": 0}}}"#,
    ] {
        let doc: Value = serde_json::from_str(bad).unwrap();
        assert!(!scenario.is_valid(&doc), "the schema takes {bad}");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.json");
        std::fs::write(&path, bad).unwrap();
        let o = run(&["scenarios", "validate", path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "validation takes {bad}");
    }
}

/// Every numeric field has a description, the unit its name gives, and the ranges agree
/// with the validation's bounds where they are written in the README.
#[test]
fn fields_say_their_unit_and_range() {
    let o = run(&["schema"]);
    let s: Value = serde_json::from_slice(&o.stdout).unwrap();
    let speed = &s["properties"]["run"]["properties"]["speed_mps"];
    assert_eq!(
        (speed["minimum"].as_f64(), speed["maximum"].as_f64()),
        (Some(0.01), Some(5.0))
    );
    assert!(speed["description"].as_str().unwrap().starts_with("[m/s] "));
    // Two built-ins have a ditch (paddy-field, ditch-crossing) and their measured ranges
    // agree: the range is enforced and written out.
    let depth =
        &s["properties"]["terrain"]["properties"]["ditches"]["items"]["properties"]["depth_m"];
    assert_eq!(
        (depth["minimum"].as_f64(), depth["maximum"].as_f64()),
        (Some(0.0001), Some(2.0))
    );
    let d = depth["description"].as_str().unwrap();
    assert!(d.contains("Valid: ≥ 0.0001, ≤ 2."), "{d}");
    // A range that differs between the built-ins depends on other fields: in words only.
    let y1 = &s["properties"]["terrain"]["properties"]["area"]["properties"]["y1_m"];
    assert!(y1.get("minimum").is_none());
    assert!(y1["description"]
        .as_str()
        .unwrap()
        .contains("depends on other fields"));
    let sigma = &s["properties"]["controller"]["properties"]["gps"]["properties"]["fixed_sigma_m"];
    assert_eq!(sigma["exclusiveMinimum"].as_f64(), Some(0.0));
    let mut missing = Vec::new();
    fn walk(v: &Value, path: &str, missing: &mut Vec<String>) {
        if let Some(props) = v.get("properties").and_then(Value::as_object) {
            for (k, p) in props {
                let numeric = matches!(p.get("type"), Some(t) if t.to_string().contains("number") || t.to_string().contains("integer"));
                if numeric
                    && p.get("description")
                        .and_then(Value::as_str)
                        .is_none_or(str::is_empty)
                {
                    missing.push(format!("{path}.{k}"));
                }
                walk(p, &format!("{path}.{k}"), missing);
            }
        }
        for key in ["items", "anyOf", "oneOf", "allOf"] {
            match v.get(key) {
                Some(Value::Array(list)) => list.iter().for_each(|x| walk(x, path, missing)),
                Some(x) => walk(x, path, missing),
                None => {}
            }
        }
    }
    walk(&s, "", &mut missing);
    assert_eq!(
        missing,
        Vec::<String>::new(),
        "numeric fields without a description"
    );
}
