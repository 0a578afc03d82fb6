//! The instruction-count gate's comparison: the counts of one run of `benches/benches/instructions.rs`
//! (gungraun's JSON lines) against the committed baseline, `benches/instructions-baseline.json`.
//!
//! A benchmark fails when it costs more than the baseline's threshold above its baseline
//! count; one missing from the run, or new in it, fails too. Counts are comparable only when
//! measured with the same compiler, target, valgrind, gungraun runner and C library: where
//! any of those differs the gate says so in a banner and does not pass (unless the caller
//! accepts the mismatch explicitly). A different CPU is only noted: libc picks its string
//! routines by CPU features, which can shift a count slightly, and is gated anyway.

use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

/// The threshold of a new baseline, % above the baseline count.
pub const DEFAULT_THRESHOLD_PCT: f64 = 3.0;

/// What the counts were measured with. Every field but `cpu` must match for the counts to
/// be comparable.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasuredWith {
    /// `rustc -vV`'s version line and LLVM version, e.g. "rustc 1.95.0 (59807616e
    /// 2026-04-14), LLVM 22.1.2".
    pub rustc: String,
    /// The host target triple of that rustc.
    pub target: String,
    /// `valgrind --version`.
    pub valgrind: String,
    /// `gungraun-runner --version`.
    pub gungraun: String,
    /// `getconf GNU_LIBC_VERSION` (libm's sin, atan, pow... are in the counts).
    pub libc: String,
    /// The CPU's model name and the features libc dispatches on (noted, not required).
    pub cpu: String,
}

impl MeasuredWith {
    /// The fields that must match, as (name, value).
    fn required(&self) -> [(&'static str, &str); 5] {
        [
            ("rustc", &self.rustc),
            ("target", &self.target),
            ("valgrind", &self.valgrind),
            ("gungraun", &self.gungraun),
            ("libc", &self.libc),
        ]
    }
}

/// The committed baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// What this file is and how to refresh it.
    pub about: String,
    /// A benchmark fails when it costs more than this many % above its count here.
    pub threshold_pct: f64,
    /// What the counts were measured with.
    pub measured_with: MeasuredWith,
    /// Instructions per benchmark, by name (`group/function.id`).
    pub benchmarks: BTreeMap<String, u64>,
}

/// The text of [`Baseline::about`].
pub const ABOUT: &str = "Instructions per benchmark of benches/benches/instructions.rs \
(callgrind, via gungraun), gated by scripts/instructions-gate.sh; refresh on purpose with \
scripts/instructions-gate.sh --update (BENCHMARKS.md).";

impl Baseline {
    /// A baseline of `counts` measured with `with`, at `threshold_pct`.
    pub fn new(threshold_pct: f64, with: MeasuredWith, counts: BTreeMap<String, u64>) -> Self {
        Self {
            about: ABOUT.to_string(),
            threshold_pct,
            measured_with: with,
            benchmarks: counts,
        }
    }

    /// The file's text: pretty JSON with a final newline.
    pub fn to_json(&self) -> Result<String, String> {
        serde_json::to_string_pretty(self)
            .map(|s| s + "\n")
            .map_err(|e| e.to_string())
    }
}

/// Instructions per benchmark from gungraun's `--output-format=json` (one JSON object a
/// line; other lines are refused), by name `group/function.id`.
pub fn parse_run(jsonl: &str) -> Result<BTreeMap<String, u64>, String> {
    let mut out = BTreeMap::new();
    for (n, line) in jsonl.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let v: serde_json::Value =
            serde_json::from_str(line).map_err(|e| format!("line {}: {e}", n + 1))?;
        let (name, ir) = benchmark_count(&v).map_err(|e| format!("line {}: {e}", n + 1))?;
        if out.insert(name.clone(), ir).is_some() {
            return Err(format!("line {}: benchmark {name} twice", n + 1));
        }
    }
    Ok(out)
}

/// One summary's name and callgrind's total `Ir`.
fn benchmark_count(v: &serde_json::Value) -> Result<(String, u64), String> {
    let text = |key: &str| v.get(key).and_then(serde_json::Value::as_str);
    let function = text("function_name").ok_or("no function_name")?;
    let group = text("group").unwrap_or("");
    let mut name = if group.is_empty() {
        function.to_string()
    } else {
        format!("{group}/{function}")
    };
    if let Some(id) = text("id") {
        name = format!("{name}.{id}");
    }
    let profiles = v
        .get("profiles")
        .and_then(serde_json::Value::as_array)
        .ok_or_else(|| format!("{name}: no profiles"))?;
    let callgrind = profiles
        .iter()
        .find(|p| p.get("tool").and_then(serde_json::Value::as_str) == Some("Callgrind"))
        .ok_or_else(|| format!("{name}: no callgrind profile"))?;
    let ir = callgrind
        .pointer("/data/total/metrics/Ir/values/new")
        .and_then(serde_json::Value::as_u64)
        .ok_or_else(|| format!("{name}: no total Ir in the callgrind profile"))?;
    Ok((name, ir))
}

/// One benchmark's line of the report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// Within the threshold either way.
    Ok,
    /// More than the threshold above the baseline: fails the gate.
    Regressed,
    /// More than the threshold below the baseline: reported, passes.
    Improved,
    /// In the baseline, not in this run: fails the gate.
    Missing,
    /// In this run, not in the baseline: fails the gate until the baseline is updated.
    New,
}

/// One benchmark: before, after, change.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// `group/function.id`.
    pub name: String,
    /// Baseline instructions.
    pub before: Option<u64>,
    /// This run's instructions.
    pub after: Option<u64>,
    /// (after − before) / before, %.
    pub change_pct: Option<f64>,
    /// What it means at the threshold.
    pub verdict: Verdict,
}

/// The gate's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Comparable, nothing regressed, missing or new.
    Pass,
    /// Something regressed, went missing or is new.
    Fail,
    /// Measured with something else than the baseline and not accepted: nothing gated.
    NotComparable,
}

impl Outcome {
    /// The process exit code: 0, 1, 3.
    pub fn exit_code(self) -> i32 {
        match self {
            Outcome::Pass => 0,
            Outcome::Fail => 1,
            Outcome::NotComparable => 3,
        }
    }
}

/// The comparison of a run with the baseline, ready to print.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Per benchmark, by name.
    pub rows: Vec<Row>,
    /// The threshold, %.
    pub threshold_pct: f64,
    /// (field, baseline's, this run's) for each required field that differs.
    pub mismatches: Vec<(&'static str, String, String)>,
    /// The CPU, where it differs: (baseline's, this run's).
    pub cpu_differs: Option<(String, String)>,
    /// Whether the caller accepts comparing across `mismatches`.
    pub accept_mismatch: bool,
}

/// Compare `run` (measured with `with`) against `baseline`.
pub fn compare(
    baseline: &Baseline,
    run: &BTreeMap<String, u64>,
    with: &MeasuredWith,
    accept_mismatch: bool,
) -> Report {
    let threshold = baseline.threshold_pct;
    let names: BTreeSet<&String> = baseline.benchmarks.keys().chain(run.keys()).collect();
    let rows = names
        .into_iter()
        .map(|name| {
            let before = baseline.benchmarks.get(name).copied();
            let after = run.get(name).copied();
            let (change_pct, verdict) = match (before, after) {
                (Some(b), Some(a)) => {
                    let pct = change_pct(b, a);
                    let v = if pct > threshold {
                        Verdict::Regressed
                    } else if pct < -threshold {
                        Verdict::Improved
                    } else {
                        Verdict::Ok
                    };
                    (Some(pct), v)
                }
                (Some(_), None) => (None, Verdict::Missing),
                (None, _) => (None, Verdict::New),
            };
            Row {
                name: name.clone(),
                before,
                after,
                change_pct,
                verdict,
            }
        })
        .collect();
    let mismatches = baseline
        .measured_with
        .required()
        .into_iter()
        .zip(with.required())
        .filter(|((_, a), (_, b))| a != b)
        .map(|((field, a), (_, b))| (field, a.to_string(), b.to_string()))
        .collect();
    let cpu_differs = (baseline.measured_with.cpu != with.cpu)
        .then(|| (baseline.measured_with.cpu.clone(), with.cpu.clone()));
    Report {
        rows,
        threshold_pct: threshold,
        mismatches,
        cpu_differs,
        accept_mismatch,
    }
}

/// (after − before) / before in %; +∞ from a zero baseline to anything above it.
pub fn change_pct(before: u64, after: u64) -> f64 {
    if before == 0 {
        return if after == 0 { 0.0 } else { f64::INFINITY };
    }
    (after as f64 - before as f64) / before as f64 * 100.0
}

impl Report {
    /// How many rows have verdict `v`.
    pub fn count(&self, v: Verdict) -> usize {
        self.rows.iter().filter(|r| r.verdict == v).count()
    }

    /// Pass, fail or not comparable.
    pub fn outcome(&self) -> Outcome {
        if !self.mismatches.is_empty() && !self.accept_mismatch {
            return Outcome::NotComparable;
        }
        let failed = self.count(Verdict::Regressed) + self.count(Verdict::Missing);
        if failed + self.count(Verdict::New) > 0 {
            Outcome::Fail
        } else {
            Outcome::Pass
        }
    }

    /// The banner about what differs from the baseline's measurement, empty where nothing
    /// does.
    pub fn banner(&self) -> String {
        let mut s = String::new();
        if !self.mismatches.is_empty() {
            let bar = "!".repeat(88);
            let _ = writeln!(s, "{bar}");
            let _ = writeln!(
                s,
                "!! NOT MEASURED WITH THE BASELINE'S TOOLCHAIN: instruction counts are not \
                 comparable"
            );
            for (field, base, now) in &self.mismatches {
                let _ = writeln!(s, "!!   {field:<9} baseline: {base}");
                let _ = writeln!(s, "!!   {:<9} this run: {now}", "");
            }
            if self.accept_mismatch {
                let _ = writeln!(
                    s,
                    "!! Accepted by PADDYSIM_INSTRUCTIONS_ACCEPT_MISMATCH=1: gated anyway, \
                     across the difference."
                );
            } else {
                let _ = writeln!(
                    s,
                    "!! Nothing is gated (exit 3). Build with the pinned toolchain \
                     (rust-toolchain.toml),"
                );
                let _ = writeln!(
                    s,
                    "!! refresh the baseline on purpose (scripts/instructions-gate.sh --update), \
                     or accept"
                );
                let _ = writeln!(
                    s,
                    "!! the comparison with PADDYSIM_INSTRUCTIONS_ACCEPT_MISMATCH=1."
                );
            }
            let _ = writeln!(s, "{bar}");
        }
        if let Some((base, now)) = &self.cpu_differs {
            let _ = writeln!(
                s,
                "NOTE: another CPU than the baseline's (baseline: {base}; this run: {now}): \
                 libc picks its string routines by CPU features, so counts may shift slightly. \
                 Gated anyway."
            );
        }
        s
    }

    /// The table (before, after, change, verdict per benchmark) and the result lines.
    pub fn table(&self) -> String {
        let gated = self.outcome() != Outcome::NotComparable;
        let w = self
            .rows
            .iter()
            .map(|r| r.name.len())
            .max()
            .unwrap_or(9)
            .max(9);
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:<w$}  {:>14}  {:>14}  {:>9}  verdict (threshold +{:.1} %)",
            "benchmark", "before", "after", "change", self.threshold_pct
        );
        for r in &self.rows {
            let num = |n: Option<u64>| n.map_or_else(|| "-".to_string(), thousands);
            let change = r
                .change_pct
                .map_or_else(|| "-".to_string(), |p| format!("{p:+.2} %"));
            let verdict = match (gated, r.verdict) {
                (_, Verdict::Missing) => "MISSING from this run".to_string(),
                (_, Verdict::New) => "NEW: not in the baseline".to_string(),
                (false, _) => "not comparable".to_string(),
                (true, Verdict::Ok) => "ok".to_string(),
                (true, Verdict::Regressed) => "REGRESSED".to_string(),
                (true, Verdict::Improved) => "improved".to_string(),
            };
            let _ = writeln!(
                s,
                "{:<w$}  {:>14}  {:>14}  {:>9}  {verdict}",
                r.name,
                num(r.before),
                num(r.after),
                change
            );
        }
        let _ = writeln!(s);
        let regressed = self.count(Verdict::Regressed);
        let improved = self.count(Verdict::Improved);
        let ok = self.count(Verdict::Ok);
        let missing = self.count(Verdict::Missing);
        let new = self.count(Verdict::New);
        let outcome = self.outcome();
        let head = match outcome {
            Outcome::Pass => "PASS",
            Outcome::Fail => "FAIL",
            Outcome::NotComparable => "NOT COMPARABLE, nothing gated",
        };
        let _ = writeln!(
            s,
            "result: {head}: {regressed} regressed (> +{:.1} %), {improved} improved (< -{:.1} \
             %), {ok} within, {missing} missing, {new} new",
            self.threshold_pct, self.threshold_pct
        );
        if gated && regressed > 0 {
            let _ = writeln!(
                s,
                "  A regression is accepted only on purpose: scripts/instructions-gate.sh \
                 --update, and commit the baseline."
            );
        }
        if gated && improved > 0 {
            let _ = writeln!(
                s,
                "  Improved: scripts/instructions-gate.sh --update locks the gain in, so a \
                 later regression is measured from it."
            );
        }
        if missing + new > 0 {
            let _ = writeln!(
                s,
                "  The set of benchmarks changed: scripts/instructions-gate.sh --update records \
                 it."
            );
        }
        // The plain closing line: N passed, N failed.
        let (passed, failed) = if gated {
            (ok + improved, regressed + missing + new)
        } else {
            (0, self.rows.len())
        };
        let _ = writeln!(s, "instructions: {passed} passed, {failed} failed");
        s
    }
}

/// `n` with a comma every three digits.
pub fn thousands(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with() -> MeasuredWith {
        MeasuredWith {
            rustc: "rustc 1.95.0 (59807616e 2026-04-14), LLVM 22.1.2".into(),
            target: "x86_64-unknown-linux-gnu".into(),
            valgrind: "valgrind-3.19.0".into(),
            gungraun: "gungraun-runner 0.20.1".into(),
            libc: "glibc 2.36".into(),
            cpu: "Intel(R) Xeon(R) Processor; avx2 avx512f erms fsrm".into(),
        }
    }

    fn counts(pairs: &[(&str, u64)]) -> BTreeMap<String, u64> {
        pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect()
    }

    fn baseline() -> Baseline {
        Baseline::new(3.0, with(), counts(&[("g/a.x", 1000), ("g/b.y", 20_000)]))
    }

    const LINE: &str = r#"{"function_name":"soil_tyre_force","group":"hot_paths","id":"driven","profiles":[{"tool":"Callgrind","data":{"total":{"metrics":{"Ir":{"values":{"new":954,"old":950}}}}}}]}"#;

    #[test]
    fn parses_gungraun_json_lines() {
        let run = parse_run(&format!("{LINE}\n\n")).unwrap();
        assert_eq!(run, counts(&[("hot_paths/soil_tyre_force.driven", 954)]));
        assert!(parse_run(&format!("{LINE}\n{LINE}\n"))
            .unwrap_err()
            .contains("twice"));
        assert!(parse_run("Compiling...\n").is_err());
        assert!(parse_run(r#"{"function_name":"f","profiles":[]}"#).is_err());
    }

    #[test]
    fn within_the_threshold_passes_and_above_it_fails() {
        let b = baseline();
        let r = compare(
            &b,
            &counts(&[("g/a.x", 1030), ("g/b.y", 20_000)]),
            &with(),
            false,
        );
        assert_eq!(r.outcome(), Outcome::Pass);
        let r = compare(
            &b,
            &counts(&[("g/a.x", 1031), ("g/b.y", 20_000)]),
            &with(),
            false,
        );
        assert_eq!(r.outcome(), Outcome::Fail);
        assert_eq!(r.rows[0].verdict, Verdict::Regressed);
        assert!(r.table().contains("REGRESSED"));
        assert!(r.table().contains("instructions: 1 passed, 1 failed"));
    }

    #[test]
    fn improvements_are_reported_and_pass() {
        let r = compare(
            &baseline(),
            &counts(&[("g/a.x", 900), ("g/b.y", 20_000)]),
            &with(),
            false,
        );
        assert_eq!(r.outcome(), Outcome::Pass);
        assert_eq!(r.rows[0].verdict, Verdict::Improved);
        let t = r.table();
        assert!(t.contains("-10.00 %") && t.contains("improved") && t.contains("locks the gain"));
    }

    #[test]
    fn missing_and_new_benchmarks_fail() {
        let r = compare(&baseline(), &counts(&[("g/a.x", 1000)]), &with(), false);
        assert_eq!(r.outcome(), Outcome::Fail);
        assert!(r.table().contains("MISSING"));
        let r = compare(
            &baseline(),
            &counts(&[("g/a.x", 1000), ("g/b.y", 20_000), ("g/c.z", 5)]),
            &with(),
            false,
        );
        assert_eq!(r.outcome(), Outcome::Fail);
        assert!(r.table().contains("NEW"));
    }

    #[test]
    fn another_toolchain_is_not_comparable_unless_accepted() {
        let mut other = with();
        other.rustc = "rustc 1.96.0 (abc 2026-06-01), LLVM 22.1.5".into();
        let same = counts(&[("g/a.x", 1000), ("g/b.y", 20_000)]);
        let r = compare(&baseline(), &same, &other, false);
        assert_eq!(r.outcome(), Outcome::NotComparable);
        assert_eq!(r.outcome().exit_code(), 3);
        assert!(r
            .banner()
            .contains("NOT MEASURED WITH THE BASELINE'S TOOLCHAIN"));
        assert!(r.banner().contains("1.96.0"));
        assert!(r.table().contains("0 passed, 2 failed"));
        let r = compare(&baseline(), &same, &other, true);
        assert_eq!(r.outcome(), Outcome::Pass);
        assert!(r.banner().contains("Accepted"));
    }

    #[test]
    fn another_cpu_is_noted_and_gated() {
        let mut other = with();
        other.cpu = "AMD EPYC; avx2".into();
        let r = compare(
            &baseline(),
            &counts(&[("g/a.x", 1000), ("g/b.y", 20_000)]),
            &other,
            false,
        );
        assert_eq!(r.outcome(), Outcome::Pass);
        assert!(r.banner().starts_with("NOTE: another CPU"));
    }

    #[test]
    fn baseline_round_trips() {
        let b = baseline();
        let back: Baseline = serde_json::from_str(&b.to_json().unwrap()).unwrap();
        assert_eq!(back, b);
    }

    #[test]
    fn formats() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(954), "954");
        assert_eq!(thousands(26_050), "26,050");
        assert_eq!(thousands(71_388_950), "71,388,950");
        assert_eq!(change_pct(0, 1), f64::INFINITY);
    }
}
