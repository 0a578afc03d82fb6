//! Embeds the git commit the binary is built from (`PADDYSIM_GIT_COMMIT`, for
//! `provenance.json`): `git rev-parse HEAD`, with `-dirty` when the work tree has changes,
//! and "unknown" outside a checkout or without git (a crate built from a source archive).

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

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
    // Build again when HEAD moves (a commit, a checkout) or the branch's ref changes.
    for path in ["HEAD", "index"] {
        if let Some(p) = git(&["rev-parse", "--git-path", path]) {
            println!("cargo:rerun-if-changed={p}");
        }
    }
    if let Some(common) = git(&["rev-parse", "--git-common-dir"]) {
        println!("cargo:rerun-if-changed={common}/refs/heads");
        println!("cargo:rerun-if-changed={common}/packed-refs");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
