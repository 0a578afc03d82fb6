#!/usr/bin/env bash
# Measure README's generated tables again with the release binary and write them into
# README.md: the tune's verification (`paddysim tune --generations 2`, about 30 s of CPU)
# and the physics-rate check (a sweep of run.physics_hz over seeds 1–6 for three
# scenarios, about 15 s). Each table is kept in scripts/readme-tables/NAME.md, the tool's
# own output, and README holds it between `<!-- readme-tables:NAME -->` markers;
# sim/tests/readme_tables.rs (in `cargo test`, so in CI) fails when README differs from
# these files or when the findings list differs from sim/tests/paper_findings.rs's
# #[ignore] markers. Run this after a change that moves the figures, and commit the
# result. Usage: bash scripts/readme-tables.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p sim --bin paddysim
bin="${CARGO_TARGET_DIR:-target}/release/paddysim"
tables=scripts/readme-tables
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# The tune: verification.md without its title, its sections as bold lines (README's
# headings are its own).
"$bin" tune --generations 2 --no-figures --out "$tmp/tune" >/dev/null
sed -e '1{/^# /d}' -e 's/^## \(.*\)$/**\1**/' "$tmp/tune/verification.md" |
  sed -e '/./,$!d' >"$tables/tune.md"

# The physics rate: one sweep per scenario over the rates, the same seeds for every rate.
rates="100, 200, 400, 800"
for s in paper-row-0.3 paper-row-1.2 go-turn-back; do
  printf '{"base": "%s", "axes": [{"path": "run.physics_hz", "values": [%s]}], "seeds": 6}\n' \
    "$s" "$rates" >"$tmp/$s.json"
  "$bin" sweep "$tmp/$s.json" --out "$tmp/rate-$s" --no-figures >/dev/null 2>&1
done
python3 - "$tmp" >"$tables/physics-rate.md" <<'PY'
import json, sys
tmp = sys.argv[1]
scenarios = ["paper-row-0.3", "paper-row-1.2", "go-turn-back"]
cells = {s: json.load(open(f"{tmp}/rate-{s}/summary.json")) for s in scenarios}
rates = [int(c["values"][0][1]) for c in cells[scenarios[0]]]
print("| scenario, over seeds 1–6 | " + " | ".join(f"{r} Hz" for r in rates) + " |")
print("|---|" + "---|" * len(rates))
for s in scenarios:
    for stat in ["mean", "median"]:
        row = [f'{100 * c["xte_rms"][stat + "_m"]:.2f} / {100 * c["true_rms"][stat + "_m"]:.2f}'
               for c in cells[s]]
        print(f"| {s}, {stat} | " + " | ".join(row) + " |")
PY

# --workspace, not -p sim: the test build shares the workspace's resolved features (no rebuild).
PADDYSIM_UPDATE_README=1 cargo test -q --workspace --test readme_tables
git diff --stat -- README.md "$tables"
