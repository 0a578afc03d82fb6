//! Counts given on the command line, checked once for every command.

use anyhow::{bail, Result};

/// Most worker threads per core: more only adds switching (the runs are CPU-bound).
const THREADS_PER_CORE: usize = 4;

/// `--threads N`: refused at 0; above `THREADS_PER_CORE` × the cores, capped with a
/// warning. `None` is all cores.
pub fn threads(arg: Option<usize>) -> Result<Option<usize>> {
    let Some(n) = arg else {
        return Ok(None);
    };
    if n == 0 {
        bail!("--threads 0: must be at least 1 (leave it out for all cores)");
    }
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let cap = cores * THREADS_PER_CORE;
    if n > cap {
        eprintln!(
            "warning: --threads {n} is more than {THREADS_PER_CORE} per core on {cores} cores: using {cap}"
        );
        return Ok(Some(cap));
    }
    Ok(Some(n))
}

/// A count that must be at least 1 (`--repeats`, `--seeds`, `--generations`).
pub fn at_least_one(flag: &str, n: u64) -> Result<()> {
    if n == 0 {
        bail!("{flag} 0: must be at least 1");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Caught: `--threads 2000` and `bench --repeats 0` were accepted.
    #[test]
    fn zero_is_refused_and_a_huge_thread_count_is_capped() {
        assert!(threads(Some(0)).is_err());
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        assert_eq!(threads(Some(2000)).unwrap(), Some(cores * THREADS_PER_CORE));
        assert_eq!(threads(Some(1)).unwrap(), Some(1));
        assert_eq!(threads(None).unwrap(), None);
        assert!(at_least_one("--repeats", 0).is_err());
    }
}
