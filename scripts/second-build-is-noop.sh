#!/usr/bin/env bash
# A second build with nothing changed compiles nothing. sim/build.rs embeds the git commit;
# it once ran a plain `git status`, which rewrites .git/index whenever the index's stat data
# is stale (always, the first time in a fresh clone), and watched that file, so a build ran
# it again and recompiled `sim` (2 min 24 s in release); it also watched `.git/packed-refs`,
# which a repository may lack, and cargo counts a missing file as changed on every build.
#
# The check: make the build script run again (touch sim/build.rs) with the index stale
# (touch README.md: its stat no longer matches the index; no build reads it), build, build
# again; the second build must compile nothing. The build is the test command's
# (`cargo test --workspace --no-run`), so after `cargo test --workspace` only `sim` and what
# depends on it build again. Exit 1 when the second build compiled something.
set -euo pipefail
cd "$(dirname "$0")/.."
touch sim/build.rs README.md
cargo test --workspace --no-run
second="$(cargo test --workspace --no-run 2>&1)"
if grep -q "Compiling" <<<"$second"; then
  echo "FAIL: the second build, with nothing changed, compiled:" >&2
  echo "$second" >&2
  exit 1
fi
echo "second build: nothing compiled"
