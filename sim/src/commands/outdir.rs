//! Output directories: one writer at a time, and nothing written outside them.

use super::provenance::Kind;
use anyhow::{bail, Context, Result};
use std::fs::{File, TryLockError};
use std::path::{Component, Path, PathBuf};

/// An advisory lock on an output directory, held until dropped. A second paddysim on the
/// same `--out` refuses at once instead of replacing the results file the first is
/// appending to. The locks are the operating system's (flock), so a process killed with -9
/// leaves no stale lock behind.
///
/// Two locks are taken. The directory's own (flock on its descriptor): no `rm` can swap it
/// underneath, where a lock file deleted while a sweep ran let a second sweep start and
/// unlink the results file the first still appended to. And `DIR/.paddysim.lock` as
/// before, because on a network file system (NFS) a directory's flock is only the
/// client's, while a file's reaches the server and holds between machines.
#[derive(Debug)]
pub struct DirLock {
    _dir: File,
    _file: File,
}

/// Create `dir` if needed, take its locks and claim it for `kind`: refused when it holds
/// another command's output, else its `provenance.json` ([`super::provenance`]) is this
/// process's from then on.
pub fn lock(dir: &Path, kind: Kind) -> Result<DirLock> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let handle = File::open(dir).with_context(|| format!("cannot open {}", dir.display()))?;
    let path = dir.join(".paddysim.lock");
    try_lock(&handle, dir, &path)?;
    let file = File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("cannot open the lock file {}", path.display()))?;
    try_lock(&file, dir, &path)?;
    super::provenance::claim(dir, kind)?;
    Ok(DirLock {
        _dir: handle,
        _file: file,
    })
}

/// Take `file`'s exclusive lock (the directory's or the lock file's) without waiting; a
/// lock held elsewhere is refused, naming `dir` and its lock file `path`.
fn try_lock(file: &File, dir: &Path, path: &Path) -> Result<()> {
    match file.try_lock() {
        Ok(()) => Ok(()),
        Err(TryLockError::WouldBlock) => bail!(
            "{} is in use by another paddysim process (lock {} and the directory's own): wait for it to finish, or use another --out",
            dir.display(),
            path.display()
        ),
        Err(TryLockError::Error(e)) => Err(e).with_context(|| {
            format!("cannot lock {} (lock {})", dir.display(), path.display())
        }),
    }
}

/// `value` as a plain file name (letters, digits, `-`, `_`, `.`, not `.` or `..`), for a
/// label that becomes a directory under `--out`; the error names `field`.
pub fn plain_name(field: &str, value: &str) -> Result<()> {
    let ok = !value.is_empty()
        && value != "."
        && value != ".."
        && value.len() <= 64
        && value
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if !ok {
        bail!(
            "{field} = {value:?}: must be a plain name of 1 to 64 letters, digits, '-', '_' or '.' (it names a directory under --out)"
        );
    }
    Ok(())
}

/// `name` made safe as one path component: every character but ASCII letters, digits, `-`
/// and `.` becomes `_` (for the default output directories named after a scenario or a
/// capture file).
pub fn sanitized_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `out/rel`, refused unless `rel` is made of plain names only, so that no path written
/// can leave `out` (no `..`, no root, no drive prefix).
pub fn under(out: &Path, rel: impl AsRef<Path>) -> Result<PathBuf> {
    let rel = rel.as_ref();
    if rel.as_os_str().is_empty() || !rel.components().all(|c| matches!(c, Component::Normal(_))) {
        bail!(
            "{} would be written outside {}",
            rel.display(),
            out.display()
        );
    }
    Ok(out.join(rel))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Caught: a second sweep on the same `--out` replaced the results file the first was
    /// appending to.
    #[test]
    fn a_second_lock_on_a_directory_is_refused_until_the_first_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let first = lock(dir.path(), Kind::Sweep).unwrap();
        let e = lock(dir.path(), Kind::Sweep).unwrap_err().to_string();
        assert!(e.contains("in use by another paddysim"), "{e}");
        drop(first);
        lock(dir.path(), Kind::Sweep).unwrap();
    }

    /// Caught: with `DIR/.paddysim.lock` deleted while a sweep ran, a second sweep took a
    /// new lock file and started.
    #[test]
    fn a_deleted_lock_file_does_not_free_the_directory() {
        let dir = tempfile::tempdir().unwrap();
        let _first = lock(dir.path(), Kind::Sweep).unwrap();
        std::fs::remove_file(dir.path().join(".paddysim.lock")).unwrap();
        let e = lock(dir.path(), Kind::Sweep).unwrap_err().to_string();
        assert!(
            e.contains("in use by another paddysim process (lock")
                && e.contains(".paddysim.lock and the directory's own)"),
            "{e}"
        );
    }

    /// Caught: a tune target labelled `..`, or a soil `x/../../../escaped`, wrote outside
    /// `--out`.
    #[test]
    fn sanitized_names_are_one_plain_component() {
        assert_eq!(sanitized_name("paper-row-0.7"), "paper-row-0.7");
        assert_eq!(sanitized_name("../a b/c\\d"), ".._a_b_c_d");
        assert!(plain_name("x", &sanitized_name("rtk capture (1)")).is_ok());
    }

    #[test]
    fn names_and_paths_stay_under_the_output_directory() {
        for bad in ["..", ".", "", "x/../../../escaped", "a/b", "/abs"] {
            assert!(plain_name("targets[0].label", bad).is_err(), "{bad}");
        }
        plain_name("targets[0].label", "0.7-paddy_soft").unwrap();
        let out = Path::new("out");
        assert!(under(out, "../x").is_err());
        assert!(under(out, "/etc/passwd").is_err());
        assert!(under(out, "a/../../b").is_err());
        assert_eq!(
            under(out, "0.7/search.json").unwrap(),
            out.join("0.7/search.json")
        );
    }
}
