#!/usr/bin/env bash
# The instruction-count gate (BENCHMARKS.md, "Instruction counts"): runs the gungraun benches
# (benches/benches/instructions.rs) under valgrind's callgrind and compares each benchmark's
# instructions with the committed baseline, benches/instructions-baseline.json.
#
#   scripts/instructions-gate.sh            gate: exit 1 when a benchmark costs more than the
#                                           baseline's threshold (3 %) above its count, or a
#                                           benchmark is missing or new; exit 3 when measured
#                                           with another toolchain than the baseline's
#   scripts/instructions-gate.sh --update   refresh the baseline on purpose (or UPDATE=1)
#
# PADDYSIM_INSTRUCTIONS_ACCEPT_MISMATCH=1 compares across a toolchain mismatch (still loudly).
# Installs what is missing: valgrind (apt-get) and gungraun-runner at the version of the
# gungraun crate in Cargo.lock (cargo install, a few minutes once).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS

update=()
case "${1:-}" in
"") ;;
--update) update=(--update) ;;
*)
  echo "usage: $0 [--update]" >&2
  exit 2
  ;;
esac
if [ "${UPDATE:-}" = 1 ]; then update=(--update); fi

if ! command -v valgrind >/dev/null 2>&1; then
  echo "instructions-gate: installing valgrind" >&2
  sudo=()
  if [ "$(id -u)" != 0 ]; then sudo=(sudo); fi
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq valgrind >/dev/null
fi

version="$(awk '$0 == "name = \"gungraun\"" { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)"
if [ -z "$version" ]; then
  echo "instructions-gate: no gungraun in Cargo.lock" >&2
  exit 2
fi
if [ "$(gungraun-runner --version 2>/dev/null || true)" != "gungraun-runner $version" ]; then
  echo "instructions-gate: installing gungraun-runner $version" >&2
  cargo install gungraun-runner --version "$version" --locked
  found="$(gungraun-runner --version 2>/dev/null || true)"
  if [ "$found" != "gungraun-runner $version" ]; then
    echo "instructions-gate: gungraun-runner on PATH is '$found', not $version" >&2
    exit 2
  fi
fi

out="${CARGO_TARGET_DIR:-target}/instructions"
mkdir -p "$out"
run="$out/run.jsonl"
rm -f "$run"
bench=0
exe="$(cargo bench -p paddysim-benches --bench instructions --no-run --message-format=json |
  sed -n 's/.*"executable":"\([^"]*\)".*/\1/p' | tail -n 1)"
if [ -z "$exe" ]; then
  echo "instructions-gate: the benchmarks did not build" >&2
  exit 1
fi
# Run a copy of the bench binary from a path of fixed length: the process's own path (argv[0],
# and the binary's line in /proc/self/maps, which the Rust runtime's start-up reads through
# glibc) leaves allocations of its length on the heap, and malloc's state moves the counts of
# the allocating benchmarks by up to 0.3 % between checkouts at different paths. From here the
# counts are the same wherever the repository is.
tmp="$(mktemp -d /tmp/paddysim-instructions.XXXXXXXX)"
trap 'rm -rf "$tmp"' EXIT
cp "$exe" "$tmp/bench"
# stdout: one JSON summary a line per benchmark; gungraun's messages on stderr.
"$tmp/bench" --bench --output-format=json >"$run" || bench=$?
if [ "$bench" != 0 ]; then
  echo "instructions-gate: the benchmarks failed (exit $bench)" >&2
  if [ ${#update[@]} != 0 ]; then
    echo "instructions-gate: not updating the baseline from a failed run" >&2
    exit 1
  fi
fi

gate=0
cargo run -q -p instructions-gate -- --run "$run" --baseline benches/instructions-baseline.json \
  "${update[@]}" || gate=$?
echo "instructions-gate: $((SECONDS - start)) s"
if [ "$bench" != 0 ] && [ "$gate" = 0 ]; then gate=1; fi
exit "$gate"
