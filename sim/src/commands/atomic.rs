//! Output files written whole or not at all.
//!
//! Every file a command writes goes first to a temporary file beside it
//! (`.NAME.PID.N.tmp`, in the same directory, so the rename stays on one file system) and
//! is renamed over `NAME` once complete. A full disk, a quota or a kill in the middle of a
//! write leaves the old file (or none), never a file cut short: a `plan.json` cut short
//! used to make the resume say "holds another sweep", a `log.csv` cut short made
//! `paddysim report` fail on a run that had exited 2. A failed write removes its temporary
//! file. The files a resume trusts (results, plans, a tune's records, a gate baseline) are
//! also synced to the disk before the rename, and the rename after it ([`write_synced`]),
//! so that a power cut does not leave a name pointing at an empty file.

use anyhow::{Context, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Write `bytes` as `path`, whole or not at all.
pub fn write(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    write_with(path, ToDisk::No, |f| f.write_all(bytes.as_ref()))
}

/// [`write()`], synced: the file's data before the rename, the directory's entry after it.
pub fn write_synced(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    write_with(path, ToDisk::Yes, |f| f.write_all(bytes.as_ref()))
}

/// Whether a file is synced to the disk before it takes its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ToDisk {
    No,
    Yes,
}

/// Write `path` by `fill` into a temporary file, then rename it; any error of `fill`, of
/// the sync or of the rename leaves `path` as it was and removes the temporary file.
fn write_with(
    path: &Path,
    sync: ToDisk,
    fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let mut file = AtomicFile::create(path)?;
    let filled = fill(&mut file.writer);
    filled
        .map_err(anyhow::Error::from)
        .and_then(|()| file.commit(sync))
        .with_context(|| format!("cannot write {}", path.display()))
}

/// A file being written under a temporary name: [`AtomicFile::commit`] gives it its name,
/// dropping it without a commit removes it. For output written as it is made (a replay's
/// CSV, one row per tick), so that it need not sit in memory whole.
#[derive(Debug)]
pub struct AtomicFile {
    writer: BufWriter<File>,
    tmp: PathBuf,
    path: PathBuf,
    committed: bool,
}

/// Tells apart the temporary files of one process's threads.
static NEXT_TMP: AtomicU64 = AtomicU64::new(0);

impl AtomicFile {
    /// Start writing `path` (its directory exists).
    pub fn create(path: &Path) -> Result<AtomicFile> {
        let name = path
            .file_name()
            .with_context(|| format!("cannot write {}: no file name", path.display()))?;
        let tmp = path.with_file_name(format!(
            ".{}.{}.{}.tmp",
            name.to_string_lossy(),
            std::process::id(),
            NEXT_TMP.fetch_add(1, Ordering::Relaxed)
        ));
        let file =
            File::create(&tmp).with_context(|| format!("cannot write {}", path.display()))?;
        Ok(AtomicFile {
            writer: BufWriter::new(file),
            tmp,
            path: path.to_path_buf(),
            committed: false,
        })
    }

    /// Finish the file and give it its name (synced, with [`ToDisk::Yes`]).
    fn commit(mut self, sync: ToDisk) -> Result<()> {
        self.writer.flush()?;
        if sync == ToDisk::Yes {
            self.writer.get_ref().sync_all()?;
        }
        std::fs::rename(&self.tmp, &self.path)?;
        self.committed = true;
        if sync == ToDisk::Yes {
            let dir = self.path.parent().filter(|d| !d.as_os_str().is_empty());
            File::open(dir.unwrap_or(Path::new(".")))?.sync_all()?;
        }
        Ok(())
    }

    /// Finish the file and give it its name; on an error the old file stays.
    pub fn finish(self) -> Result<()> {
        let path = self.path.clone();
        self.commit(ToDisk::No)
            .with_context(|| format!("cannot write {}", path.display()))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writer.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.writer.flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            // Best effort: the temporary file is no output, and the write's error is the
            // news.
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// How many entries `dir` has: a temporary file left behind is one more.
    fn entries(dir: &Path) -> usize {
        std::fs::read_dir(dir).unwrap().count()
    }

    /// Caught: on a full disk `run`, `replay`, `schema`, `merge`, `validate` and `report`
    /// exited 2 but left their files cut short.
    #[test]
    fn a_write_that_fails_half_way_leaves_the_old_file_and_no_temporary_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plan.json");
        write_synced(&path, "old, whole\n").unwrap();
        for sync in [ToDisk::No, ToDisk::Yes] {
            let e = write_with(&path, sync, |f| {
                f.write_all(b"new, but ")?;
                f.flush()?;
                Err(std::io::Error::other("No space left on device"))
            })
            .unwrap_err();
            assert!(
                format!("{e:#}").contains("cannot write") && format!("{e:#}").contains("No space"),
                "{e:#}"
            );
            assert_eq!(std::fs::read_to_string(&path).unwrap(), "old, whole\n");
            assert_eq!(entries(dir.path()), 1);
        }
        // And where there was no file, there is none.
        let fresh = dir.path().join("summary.json");
        assert!(write_with(&fresh, ToDisk::No, |_| Err(std::io::Error::other("full"))).is_err());
        assert_eq!(entries(dir.path()), 1);
        write(&fresh, "{}\n").unwrap();
        assert_eq!(std::fs::read_to_string(&fresh).unwrap(), "{}\n");
    }

    #[test]
    fn a_streamed_file_takes_its_name_only_when_finished() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("replay.csv");
        std::fs::write(&path, "old\n").unwrap();
        let mut f = AtomicFile::create(&path).unwrap();
        writeln!(f, "t_s,offset_m").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old\n");
        assert_eq!(entries(dir.path()), 1);
        let mut f = AtomicFile::create(&path).unwrap();
        writeln!(f, "t_s,offset_m").unwrap();
        f.finish().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "t_s,offset_m\n");
        assert_eq!(entries(dir.path()), 1);
    }
}
