//! `paddysim schema`: the JSON Schema (draft 7) of scenario, sweep, tune, calibrate and compare
//! files, for an editor to complete and check them.
//!
//! The shape and the one-line descriptions come from the serde types and their doc
//! comments (schemars). Two things are added here:
//! - **the unit**, read from the field name's suffix (`_m` metres, `_mps` m/s, `_deg`
//!   degrees, …: the project's naming rule), at the start of each numeric field's
//!   description;
//! - **the range**, measured from `scenarios::validate` rather than written a second time:
//!   each numeric field of the built-in scenarios is set, one at a time, to values found by
//!   bisection until the smallest and the largest value that validation accepts are known
//!   exactly (to the bit), with the other fields at the built-in's values (a nullable
//!   field that is `null` there is measured from the first of a few plain values that
//!   validation accepts in its place). A range that
//!   depends on other fields (`run.control_hz` must divide `run.physics_hz`, wheelbase
//!   within the body) is therefore the range at those values, and a field whose accepted
//!   values are not one interval gets no range, only its description.

use anyhow::{bail, Result};
use rayon::prelude::*;
use scenarios::Scenario;
use schemars::generate::SchemaSettings;
use serde::Deserialize;
use serde_json::{Map, Value};
use std::cell::RefCell;

/// The files a schema describes.
pub const KINDS: [&str; 5] = ["scenario", "sweep", "tune", "calibrate", "compare"];

/// Units by field-name suffix, the longest suffixes first.
const UNITS: [(&str, &str); 33] = [
    ("_radps_per_sqrt_s", "rad/s/√s"),
    ("_rad_per_nm", "rad/(N·m)"),
    ("_mps_per_sqrt_s", "m/s/√s"),
    ("_rad_per_sqrt_s", "rad/√s"),
    ("_deg_per_sqrt_h", "°/√h"),
    ("_m_per_sqrt_s", "m/√s"),
    ("_rad_per_count", "rad per ADC count"),
    ("_n_s_per_m", "N·s/m"),
    ("_hz_per_s", "Hz/s"),
    ("_n_per_m", "N/m"),
    ("_s_per_m", "s/m"),
    ("_kgm2", "kg·m²"),
    ("_radps", "rad/s"),
    ("_counts", "ADC counts"),
    ("_coeff", "dimensionless"),
    ("_ratio", "dimensionless"),
    ("_prob", "probability, 0–1"),
    ("_bits", "bits"),
    ("_mps", "m/s"),
    ("_dps", "°/s"),
    ("_dph", "°/h"),
    ("_deg", "degrees"),
    ("_rad", "rad"),
    ("_per_s", "1/s"),
    ("_kg", "kg"),
    ("_nm", "N·m"),
    ("_hz", "Hz"),
    ("_pa", "Pa"),
    ("_s", "s"),
    ("_m", "m"),
    ("_n", "N"),
    ("_x", "dimensionless (a grade, rise over run)"),
    ("_y", "dimensionless (a grade, rise over run)"),
];

/// The unit a field's name gives, if it gives one.
pub fn unit_of(name: &str) -> Option<&'static str> {
    UNITS
        .iter()
        .find(|(suffix, _)| name.ends_with(suffix) && name.len() > suffix.len())
        .map(|(_, unit)| *unit)
}

/// The schema of `kind` (one of [`KINDS`]), as JSON.
pub fn schema(kind: &str) -> Result<Value> {
    let settings = SchemaSettings::draft07().with(|s| s.inline_subschemas = true);
    let mut root = match kind {
        "scenario" => settings.into_generator().into_root_schema_for::<Scenario>(),
        "sweep" => settings
            .into_generator()
            .into_root_schema_for::<sim::lab::sweep::SweepFile>(),
        "tune" => settings
            .into_generator()
            .into_root_schema_for::<sim::lab::tune::TuneFile>(),
        "calibrate" => settings
            .into_generator()
            .into_root_schema_for::<sim::lab::calibrate::CalibrateFile>(),
        "compare" => settings
            .into_generator()
            .into_root_schema_for::<sim::lab::compare::CompareFile>(),
        other => bail!("no schema {other:?}: give one of {}", KINDS.join(", ")),
    }
    .to_value();
    add_units(&mut root, None);
    if kind == "scenario" {
        add_ranges(&mut root)?;
    }
    if let Some(obj) = root.as_object_mut() {
        obj.insert(
            "$id".into(),
            Value::from(format!("https://paddysim.invalid/{kind}.schema.json")),
        );
    }
    Ok(root)
}

/// Put the unit of every property whose name has one at the start of its description.
fn add_units(node: &mut Value, name: Option<&str>) {
    let Some(obj) = node.as_object_mut() else {
        if let Some(list) = node.as_array_mut() {
            for v in list {
                add_units(v, name);
            }
        }
        return;
    };
    if let (Some(name), true) = (name, is_numeric(obj)) {
        if let Some(unit) = unit_of(name) {
            let d = obj
                .get("description")
                .and_then(Value::as_str)
                .unwrap_or_default()
                .to_string();
            obj.insert(
                "description".into(),
                Value::from(format!("[{unit}] {d}").trim_end().to_string()),
            );
        }
    }
    for (key, v) in obj.iter_mut() {
        match key.as_str() {
            "properties" => {
                if let Some(props) = v.as_object_mut() {
                    for (prop, schema) in props.iter_mut() {
                        add_units(schema, Some(prop));
                    }
                }
            }
            "items" | "anyOf" | "oneOf" | "allOf" | "additionalProperties" => add_units(v, name),
            _ => {}
        }
    }
}

fn is_numeric(obj: &Map<String, Value>) -> bool {
    let ty = |t: &Value| matches!(t.as_str(), Some("number" | "integer"));
    match obj.get("type") {
        Some(Value::Array(list)) => list.iter().any(ty),
        Some(t) => ty(t),
        None => false,
    }
}

/// A key of the f64 total order as an integer, so that bisection can run over the bits.
fn ord_key(x: f64) -> i64 {
    let b = x.to_bits() as i64;
    b ^ ((((b >> 63) as u64) >> 1) as i64)
}

fn from_key(k: i64) -> f64 {
    f64::from_bits((k ^ ((((k >> 63) as u64) >> 1) as i64)) as u64)
}

/// Whether a number has at most 6 significant digits: a bound someone wrote down.
fn is_round(x: f64) -> bool {
    if x != 0.0 && !(1e-200..=1e200).contains(&x.abs()) {
        return false;
    }
    let e = format!("{x:e}");
    let mantissa = e.split('e').next().unwrap_or_default();
    mantissa.trim_start_matches('-').replace('.', "").len() <= 6
}

/// What the validator says of one numeric field at one value.
///
/// A probe sets the field in place in the built-in's JSON, deserializes the scenario from
/// a borrow of it and validates it, then puts the value back: no copy of the document and
/// no error text per probe. (Cloning the document, deserializing the copy and formatting
/// the refusal, as a sweep cell does, took 7–9 s for the ~200,000 probes of a schema.)
struct Probe<'a> {
    doc: &'a RefCell<Value>,
    /// The field's JSON pointer (`/terrain/ditches/0/depth_m`).
    pointer: String,
    integer: bool,
}

impl Probe<'_> {
    fn accepts(&self, v: f64) -> bool {
        if self.integer {
            // Exact in f64 below 2^53; the edges beyond are found by `whole_edge`.
            return v.fract() == 0.0 && v.abs() <= 9.007e15 && self.accepts_whole(v as i128);
        }
        self.accepts_value(Value::from(v))
    }

    /// Whether the whole number `n` is accepted: a JSON integer, as u64 or i64 (serde's
    /// range for an integer field; beyond both it is no JSON integer a field can take).
    fn accepts_whole(&self, n: i128) -> bool {
        let value = match (u64::try_from(n), i64::try_from(n)) {
            (Ok(u), _) => Value::from(u),
            (_, Ok(i)) => Value::from(i),
            _ => return false,
        };
        self.accepts_value(value)
    }

    /// Whether the field accepts `value`, probed in place (see [`Probe`]).
    fn accepts_value(&self, value: Value) -> bool {
        let mut doc = self.doc.borrow_mut();
        let Some(old) = doc
            .pointer_mut(&self.pointer)
            .map(|leaf| std::mem::replace(leaf, value))
        else {
            return false;
        };
        let ok = Scenario::deserialize(&*doc).is_ok_and(|s| scenarios::validate(&s).is_ok());
        if let Some(leaf) = doc.pointer_mut(&self.pointer) {
            *leaf = old;
        }
        ok
    }

    /// The last accepted whole number from `from` (accepted) towards `to` (refused: one
    /// past the integers JSON fields take). Bisected in i128 over every u64 and i64, so a
    /// seed's bound is u64::MAX, what is accepted (an f64 bisection stopped at 9e15).
    fn whole_edge(&self, from: i128, to: i128) -> i128 {
        let (mut ok, mut bad) = (from, to);
        while (bad - ok).abs() > 1 {
            let mid = ok + (bad - ok) / 2;
            if self.accepts_whole(mid) {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        ok
    }

    /// The last accepted value from `from` (accepted) towards `to`.
    fn edge(&self, from: f64, to: f64) -> Option<f64> {
        if self.accepts(to) {
            return None;
        }
        let (mut ok, mut bad) = (i128::from(ord_key(from)), i128::from(ord_key(to)));
        while (bad - ok).abs() > 1 {
            let mid = ok + (bad - ok) / 2;
            if self.accepts(from_key(mid as i64)) {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        Some(from_key(ok as i64))
    }
}

/// Values a `null` leaf is probed with, in turn, until validation accepts one: a nullable
/// number (`actuator.linkage.max_wheel_rate_dps`, `run.control_phase_s`) has no value in
/// the built-in to measure its range from, so the first accepted one stands in for it.
const NULL_PROBES: [f64; 8] = [1.0, 0.0, 0.5, 0.1, 0.05, 10.0, 100.0, 1000.0];

/// The value a `null` leaf at `path` of `doc` is measured from: the first of
/// [`NULL_PROBES`] validation accepts there, as a real number or else as a whole one
/// (`(value, integer)`); `None` where none is (a nullable object or string, or a number
/// none of them suits: that field gets no range, as before).
fn null_start(doc: &RefCell<Value>, path: &str) -> Option<(f64, bool)> {
    let pointer = pointer_of(path);
    [false, true].into_iter().find_map(|integer| {
        let probe = Probe {
            doc,
            pointer: pointer.clone(),
            integer,
        };
        NULL_PROBES
            .iter()
            .find(|v| probe.accepts(**v))
            .map(|v| (*v, integer))
    })
}

/// The numeric and `null` leaves of a scenario's JSON: (path as sweeps write it, value,
/// integer), the value `None` for `null`.
fn numeric_leaves(v: &Value, path: String, out: &mut Vec<(String, Option<f64>, bool)>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                numeric_leaves(x, p, out);
            }
        }
        Value::Array(list) => {
            for (i, x) in list.iter().enumerate() {
                numeric_leaves(x, format!("{path}[{i}]"), out);
            }
        }
        Value::Number(n) => {
            if let Some(x) = n.as_f64() {
                out.push((path, Some(x), !n.is_f64()));
            }
        }
        Value::Null => out.push((path, None, false)),
        _ => {}
    }
}

/// The JSON pointer of a sweep path: `terrain.ditches[0].depth_m` as
/// `/terrain/ditches/0/depth_m` (field names hold neither `/` nor `~`).
fn pointer_of(path: &str) -> String {
    let mut out = String::with_capacity(path.len() + 1);
    for part in path.split('.') {
        let mut pieces = part.split('[');
        out.push('/');
        out.push_str(pieces.next().unwrap_or_default());
        for index in pieces {
            out.push('/');
            out.push_str(index.trim_end_matches(']'));
        }
    }
    out
}

/// The schema node of a sweep path (`terrain.ditches[0].depth_m`), looking through
/// `anyOf`/`oneOf`/`allOf` for the branch that has the field.
fn node_mut<'a>(node: &'a mut Value, parts: &[String]) -> Option<&'a mut Value> {
    let Some((first, rest)) = parts.split_first() else {
        return Some(node);
    };
    let (key, index) = match first.strip_suffix(']').and_then(|f| f.split_once('[')) {
        Some((k, _)) => (k, true),
        None => (first.as_str(), false),
    };
    let has = |n: &Value| n.pointer(&format!("/properties/{key}")).is_some();
    if has(node) {
        let child = node.pointer_mut(&format!("/properties/{key}"))?;
        let child = if index { items_mut(child)? } else { child };
        return node_mut(child, rest);
    }
    let (alt, i) = ["anyOf", "oneOf", "allOf"].iter().find_map(|alt| {
        let list = node.get(*alt)?.as_array()?;
        list.iter().position(has).map(|i| (*alt, i))
    })?;
    node_mut(node.get_mut(alt)?.get_mut(i)?, parts)
}

fn items_mut(node: &mut Value) -> Option<&mut Value> {
    if node.get("items").is_some() {
        return node.get_mut("items");
    }
    node.get_mut("anyOf")?
        .as_array_mut()?
        .iter_mut()
        .find(|b| b.get("items").is_some())?
        .get_mut("items")
}

/// `terrain.ditches[0].depth_m` as `terrain.ditches[].depth_m`: one field of every item.
fn without_indices(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    let mut in_index = false;
    for c in path.chars() {
        match c {
            '[' => {
                in_index = true;
                out.push('[');
            }
            ']' => {
                in_index = false;
                out.push(']');
            }
            _ if in_index => {}
            _ => out.push(c),
        }
    }
    out
}

/// A field's accepted values in one built-in: `None` for a side without a bound.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Measured {
    /// One interval.
    Interval {
        lo: Option<Bound>,
        hi: Option<Bound>,
    },
    /// Not one interval (a rate that must divide another).
    Scattered,
}

/// One end of an interval.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bound {
    value: Edge,
    exclusive: bool,
}

/// A bound's value: a real number, or a whole one of an integer field (exact up to
/// u64::MAX, which an f64 is not).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Edge {
    Real(f64),
    Whole(i128),
}

impl Edge {
    fn json(self) -> Value {
        match self {
            Edge::Real(v) => Value::from(v),
            Edge::Whole(n) => match (u64::try_from(n), i64::try_from(n)) {
                (Ok(u), _) => Value::from(u),
                (_, Ok(i)) => Value::from(i),
                _ => Value::from(n as f64),
            },
        }
    }
}

impl std::fmt::Display for Edge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Edge::Real(v) => write!(f, "{v}"),
            Edge::Whole(n) => write!(f, "{n}"),
        }
    }
}

/// The accepted values of the field at `path` of `doc` (its value there: `value`).
fn measure(doc: &RefCell<Value>, path: &str, value: f64, integer: bool) -> Measured {
    let probe = Probe {
        doc,
        pointer: pointer_of(path),
        integer,
    };
    if integer {
        return measure_whole(&probe, value as i128);
    }
    // `+ 0.0`: -0 and 0 are both accepted where 0 is; the bound is 0.
    let lo = probe.edge(value, -f64::MAX).map(|v| v + 0.0);
    let hi = probe.edge(value, f64::MAX).map(|v| v + 0.0);
    // A rate that must divide another is accepted only within rounding of the value: a
    // set of points, not a range.
    let discrete = matches!((lo, hi), (Some(a), Some(b)) if b - a <= 1e-6 * value.abs().max(1.0));
    if discrete || !one_interval(&probe, lo, value, hi) {
        return Measured::Scattered;
    }
    let bound = |v: f64, next: f64| {
        if is_round(next) && !is_round(v) {
            Bound {
                value: Edge::Real(next),
                exclusive: true,
            }
        } else {
            Bound {
                value: Edge::Real(v),
                exclusive: false,
            }
        }
    };
    Measured::Interval {
        lo: lo.map(|v| bound(v, from_key(ord_key(v) - 1) + 0.0)),
        hi: hi.map(|v| bound(v, from_key(ord_key(v) + 1))),
    }
}

/// Whether the values between the edges (or far out on a side without one) are accepted
/// too: one interval, not a scatter.
fn one_interval(probe: &Probe<'_>, lo: Option<f64>, value: f64, hi: Option<f64>) -> bool {
    let inside = |a: f64, b: f64| {
        [0.25, 0.5, 0.75].iter().all(|w| {
            let x = a + (b - a) * w;
            probe.accepts(if probe.integer { x.round() } else { x })
        })
    };
    inside(lo.unwrap_or(value.min(-1e6)).max(-1e12), value)
        && inside(value, hi.unwrap_or(value.max(1e6)).min(1e12))
}

/// [`measure`] of an integer field: its edges found exactly over every JSON integer.
fn measure_whole(probe: &Probe<'_>, value: i128) -> Measured {
    let (below, above) = (i128::from(i64::MIN) - 1, i128::from(u64::MAX) + 1);
    let lo = probe.whole_edge(value, below);
    let hi = probe.whole_edge(value, above);
    if !one_interval(probe, Some(lo as f64), value as f64, Some(hi as f64)) {
        return Measured::Scattered;
    }
    let bound = |n: i128| Bound {
        value: Edge::Whole(n),
        exclusive: false,
    };
    Measured::Interval {
        lo: Some(bound(lo)),
        hi: Some(bound(hi)),
    }
}

fn words(m: &Measured) -> String {
    match m {
        Measured::Scattered => "not one interval (see the description)".into(),
        Measured::Interval { lo, hi } => {
            let mut w = Vec::new();
            if let Some(b) = lo {
                w.push(format!(
                    "{} {}",
                    if b.exclusive { ">" } else { "≥" },
                    b.value
                ));
            }
            if let Some(b) = hi {
                w.push(format!(
                    "{} {}",
                    if b.exclusive { "<" } else { "≤" },
                    b.value
                ));
            }
            if w.is_empty() {
                "any number".into()
            } else {
                w.join(", ")
            }
        }
    }
}

/// A field's first path and its range in each built-in that has it.
type FieldRanges = (String, Vec<(&'static str, Measured)>);

/// The range of every numeric field of the built-in `name`, list items as one: (the field
/// without indices, its first path, its range), in the order of the built-in's JSON.
fn ranges_in(name: &str) -> Result<Vec<(String, String, Measured)>> {
    let s = super::scenario_input::load_scenario(name)?;
    let doc = serde_json::to_value(&s)?;
    let mut leaves = Vec::new();
    numeric_leaves(&doc, String::new(), &mut leaves);
    let doc = RefCell::new(doc);
    let mut seen = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    for (path, value, integer) in leaves {
        let generic = without_indices(&path);
        if seen.contains(&generic) {
            continue;
        }
        let start = match value {
            Some(v) => Some((v, integer)),
            None => null_start(&doc, &path),
        };
        if let Some((value, integer)) = start {
            seen.insert(generic.clone());
            let m = measure(&doc, &path, value, integer);
            out.push((generic, path, m));
        }
    }
    Ok(out)
}

/// The range of every numeric field of the built-in scenarios, measured from the
/// validator. Where every built-in that has the field (at least two) gives the same range,
/// it is a range of its own: it goes into the schema as `minimum`/`maximum` (or exclusive)
/// for the editor to check, and into the description. Where the built-ins differ, or only
/// one has the field, the range depends on (or may depend on) other fields: the
/// description gives it with the built-in it was measured in, and the editor checks
/// nothing (the validation does).
fn add_ranges(root: &mut Value) -> Result<()> {
    // Per built-in, on all cores (each probes a copy of its own JSON): every field's
    // range, list items as one.
    let names: Vec<&'static str> = scenarios::builtin::names().collect();
    let measured: Vec<Result<Vec<(String, String, Measured)>>> =
        names.par_iter().map(|name| ranges_in(name)).collect();
    // Per field: the first path, and the range in each built-in, in the built-ins' order.
    let mut fields: std::collections::BTreeMap<String, FieldRanges> =
        std::collections::BTreeMap::new();
    for (name, list) in names.into_iter().zip(measured) {
        for (generic, path, m) in list? {
            fields
                .entry(generic)
                .or_insert_with(|| (path, Vec::new()))
                .1
                .push((name, m));
        }
    }
    for (path, measured) in fields.values() {
        let parts: Vec<String> = path.split('.').map(str::to_string).collect();
        let Some(Value::Object(obj)) = node_mut(root, &parts) else {
            continue;
        };
        let (first_name, first) = measured[0];
        let same = measured.len() >= 2 && measured.iter().all(|(_, m)| *m == first);
        let text = if same {
            if let Measured::Interval { lo, hi } = first {
                for (b, inclusive, exclusive) in [
                    (lo, "minimum", "exclusiveMinimum"),
                    (hi, "maximum", "exclusiveMaximum"),
                ] {
                    if let Some(b) = b {
                        let key = if b.exclusive { exclusive } else { inclusive };
                        obj.insert(key.into(), b.value.json());
                    }
                }
            }
            format!("Valid: {}.", words(&first))
        } else {
            let each: Vec<String> = measured
                .iter()
                .map(|(n, m)| format!("{} in {n}", words(m)))
                .collect();
            if measured.len() == 1 {
                format!(
                    "Valid: {} with the other fields as in {first_name} (the range may depend                      on them; the validation has the last word).",
                    words(&first)
                )
            } else {
                format!("Valid: depends on other fields ({}).", each.join("; "))
            }
        };
        let d = obj
            .get("description")
            .and_then(Value::as_str)
            .unwrap_or_default()
            .to_string();
        obj.insert("description".into(), Value::from(format!("{d} {text}")));
    }
    Ok(())
}

/// Run `paddysim schema [KIND] [--out DIR]`: print one schema, or write all three as
/// `DIR/KIND.schema.json`.
pub fn run(kind: &str, out: Option<&std::path::Path>) -> Result<()> {
    use anyhow::Context;
    match out {
        None => println!("{}", serde_json::to_string_pretty(&schema(kind)?)?),
        Some(dir) => {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("--out {}: cannot create the directory", dir.display()))?;
            // The schemas go into a plain directory, never into another command's.
            super::provenance::check(dir, None)?;
            for k in KINDS {
                let path = dir.join(format!("{k}.schema.json"));
                super::atomic::write(
                    &path,
                    format!("{}\n", serde_json::to_string_pretty(&schema(k)?)?),
                )?;
                eprintln!("{}", path.display());
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// This thread's CPU time so far, s (Linux's /proc counts it in 1/100 s); `None`
    /// where there is no /proc.
    fn thread_cpu_s() -> Option<f64> {
        let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
        let after_name = stat.rsplit_once(") ")?.1;
        let fields: Vec<&str> = after_name.split_whitespace().collect();
        let ticks = |i: usize| fields.get(i)?.parse::<f64>().ok();
        // utime and stime: fields 14 and 15 of stat(5), 11 and 12 after the name.
        Some((ticks(11)? + ticks(12)?) / 100.0)
    }

    /// Caught: `paddysim schema` took 7–9 s: each of its ~200,000 probes cloned the
    /// built-in's JSON, deserialized the copy and formatted the refusal. The five
    /// built-ins cost 10.9 s of CPU in a debug build then, 2.0 s now: one of them (paddy-
    /// field, the most fields) more than 2 s then, well under the bound now. (The
    /// built-ins are measured on all cores; this measures one on this thread, whose CPU
    /// time is its own.)
    #[test]
    fn one_builtins_ranges_cost_little_cpu() {
        let Some(before) = thread_cpu_s() else {
            return;
        };
        let ranges = ranges_in("paddy-field").unwrap();
        let spent = thread_cpu_s().unwrap_or(before) - before;
        assert!(ranges.len() > 100, "{} fields", ranges.len());
        assert!(spent < 1.5, "paddy-field's ranges took {spent:.2} s of CPU");
    }

    /// Caught: a nullable number that is `null` in every built-in had no range, as no
    /// value there could be probed from.
    #[test]
    fn a_null_number_is_measured_from_a_value_accepted_in_its_place() {
        let ranges = ranges_in("paper-row-0.7").unwrap();
        let of = |field: &str| ranges.iter().find(|r| r.0 == field).map(|r| r.2);
        let zero = Bound {
            value: Edge::Real(0.0),
            exclusive: true,
        };
        assert_eq!(
            of("actuator.linkage.max_wheel_rate_dps"),
            Some(Measured::Interval {
                lo: Some(zero),
                hi: None
            })
        );
        // A nullable whole number is probed as one; a nullable object takes no number.
        let whole = |lo: i128, hi: i128| Measured::Interval {
            lo: Some(Bound {
                value: Edge::Whole(lo),
                exclusive: false,
            }),
            hi: Some(Bound {
                value: Edge::Whole(hi),
                exclusive: false,
            }),
        };
        assert_eq!(of("sensors.gps.station_id"), Some(whole(0, 65_535)));
        assert_eq!(of("terrain.roughness.spectrum"), None);
    }

    #[test]
    fn units_from_names() {
        assert_eq!(unit_of("depth_m"), Some("m"));
        assert_eq!(unit_of("speed_mps"), Some("m/s"));
        assert_eq!(unit_of("q_yaw_rate_radps_per_sqrt_s"), Some("rad/s/√s"));
        assert_eq!(unit_of("hardpan_damping_n_s_per_m"), Some("N·s/m"));
        assert_eq!(unit_of("compliance_rad_per_nm"), Some("rad/(N·m)"));
        assert_eq!(unit_of("kp"), None);
    }

    #[test]
    fn the_bit_order_bisects() {
        for x in [-3.5, -0.0, 0.0, 1e-300, 2.0, f64::MAX] {
            assert_eq!(from_key(ord_key(x)).to_bits(), x.to_bits());
        }
        assert!(ord_key(-1.0) < ord_key(-0.5) && ord_key(0.5) < ord_key(1.0));
        assert_eq!(from_key(ord_key(0.0) + 1), 5e-324);
        assert!(is_round(0.0001) && is_round(0.0) && !is_round(from_key(ord_key(1e-4) - 1)));
        assert!(
            !is_round(5e-324),
            "the least positive double is no written bound"
        );
    }
}
