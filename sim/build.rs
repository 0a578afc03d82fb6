//! Embeds the git commit the binary is built from (`PADDYSIM_GIT_COMMIT`, for
//! `provenance.json`): `git rev-parse HEAD`, with `-dirty` when the work tree has changes,
//! and "unknown" outside a checkout or without git (a crate built from a source archive).
//!
//! A second build with nothing changed must not run this script again (it would recompile
//! `sim`, minutes in release). So git runs with `--no-optional-locks` (a plain `git status`
//! refreshes and rewrites `.git/index`, the first time in a fresh clone), and the index is
//! not watched at all: anyone's `git status` rewrites it without changing what is built.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("--no-optional-locks")
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The source directories of the crates built into the binary (paths from `sim/`): a change
/// there can make the tree dirty or clean again, and rebuilds `sim` anyway.
const SOURCES: [&str; 6] = [
    "src",
    "../controller",
    "../vehicle-model",
    "../scenarios",
    "../reports",
    "../Cargo.lock",
];

fn main() {
    let commit = git(&["rev-parse", "HEAD"]).filter(|c| !c.is_empty());
    let value = match &commit {
        Some(c) => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{c}-dirty")
            } else {
                c.clone()
            }
        }
        None => "unknown".to_string(),
    };
    println!("cargo:rustc-env=PADDYSIM_GIT_COMMIT={value}");
    for path in watched() {
        println!("cargo:rerun-if-changed={path}");
    }
}

/// What a change of the embedded value shows in, as paths for `rerun-if-changed`: HEAD (a
/// checkout; in a worktree its own HEAD, which `--git-path` finds), the checked-out branch's
/// ref (a commit), the sources built in, and this script. Only that branch's ref: a
/// worktree shares `refs/heads` with the others, whose commits must not rebuild this one.
/// A packed ref lives in `packed-refs` until the next commit writes it loose into its
/// directory, so then the directory is watched. Cargo counts a watched path that does not
/// exist as changed on every build: only paths that exist are given.
fn watched() -> Vec<String> {
    let mut paths: Vec<String> = SOURCES.iter().map(|p| p.to_string()).collect();
    paths.push("build.rs".into());
    let git_path = |name: &str| git(&["rev-parse", "--git-path", name]);
    paths.extend(git_path("HEAD"));
    paths.extend(git_path("packed-refs"));
    let branch = git(&["symbolic-ref", "-q", "HEAD"]);
    if let Some(loose) = branch.as_deref().and_then(git_path) {
        let path = std::path::Path::new(&loose);
        match path.parent() {
            Some(dir) if !path.exists() => paths.push(dir.display().to_string()),
            _ => paths.push(loose),
        }
    }
    paths.retain(|p| std::path::Path::new(p).exists());
    paths
}
