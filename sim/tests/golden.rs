//! Golden summaries: every functional change to the controller, the world or the sensors
//! shows up here as a diff of a pinned run summary, and has to be accepted on purpose.
//!
//! Refresh after an intended change with `UPDATE_GOLDEN=1 cargo test -p sim --test golden`
//! and commit the new files together with the change that explains them. The summaries
//! depend on the build's feature set (rapier's `enhanced-determinism` is on), not on the
//! thread count or the optimisation level.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

fn check(name: &str, seed: u64) {
    let s = scenarios::builtin::get(name).unwrap().unwrap();
    let out = sim::world::run::run(&s, seed, false).unwrap();
    let text = format!("{}\n", serde_json::to_string_pretty(&out.summary).unwrap());
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}-seed{seed}.json"));
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, &text).unwrap();
        return;
    }
    let golden = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; run with UPDATE_GOLDEN=1 to create it",
            path.display()
        )
    });
    assert!(
        golden == text,
        "{name} seed {seed} changed; if intended, refresh with UPDATE_GOLDEN=1.\n--- golden\n{golden}\n--- now\n{text}"
    );
}

#[test]
fn paper_row_0_7_seed_1() {
    check("paper-row-0.7", 1);
}

#[test]
fn go_turn_back_seed_1() {
    check("go-turn-back", 1);
}

/// The log's first 27 columns (those before the wheels' were added) are pinned: the
/// SHA-256 of the first 27 columns of `paper-row-0.7` seed 1's `log.csv`. It equalled that
/// of the whole log written by the code before the wheels were logged (commit 12389bf),
/// until issue 13 moved the controller's defaults on purpose (the PV model's lever arm, the
/// position process noise), again when issue 11 added the estimator's crab angle, and when
/// issue 12 rebuilt the paddy (wheel–soil forces, soil fields, floats, drive train); it is
/// now the digest of those columns after that change.
#[test]
fn the_logs_old_columns_are_byte_identical() {
    use sha2::{Digest, Sha256};
    let s = scenarios::builtin::get("paper-row-0.7").unwrap().unwrap();
    let out = sim::world::run::run(&s, 1, true).unwrap();
    let csv = sim::world::log::ticks_csv(out.ticks.as_deref().unwrap());
    let old: String = csv
        .lines()
        .map(|l| format!("{}\n", l.split(',').take(27).collect::<Vec<_>>().join(",")))
        .collect();
    let digest: String = Sha256::digest(old.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(
        digest,
        "784ff63f79885187971c4a51e65f0ed929d8cc6eddf59c3bbbf9092e0772585a"
    );
    assert_eq!(
        csv.lines().next().unwrap().split(',').count(),
        27 + sim::world::log::COLUMNS
            .iter()
            .filter(|c| c.is_wheel())
            .count()
    );
}
