//! Counts and shards given on the command line, checked once for every command.

use anyhow::{bail, Context, Result};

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

/// Most seeds per experiment of `paddysim validate`, as a tune file's `seeds`: the suite's
/// 18 experiments on 1,000 seeds are already some hours on a laptop. Without a cap,
/// `--seeds 4000000000` tried to allocate 32 GB for its job list and `1e7` ran for ever.
pub const MAX_VALIDATE_SEEDS: u64 = 1000;

/// A count that must be in `[1, max]`, `what` saying what it counts and why it stops there.
pub fn count_within(flag: &str, n: u64, max: u64, what: &str) -> Result<()> {
    at_least_one(flag, n)?;
    if n > max {
        bail!("{flag} {n}: must be in [1, {max}] ({what})");
    }
    Ok(())
}

/// `--seed N`: a whole number in `[0, u64::MAX]`, the range of a scenario's seeds. A
/// negative number is taken as the flag's value (not as another option) so that it gets
/// this message, not clap's tip to write `-- -1`.
pub fn seed(text: &str) -> Result<u64, String> {
    text.trim().parse::<u64>().map_err(|_| {
        format!(
            "the seed must be a non-negative whole number, at most {} (u64::MAX)",
            u64::MAX
        )
    })
}

/// A shard `K/N`, parsed.
pub fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let (k, n) = text
        .split_once('/')
        .with_context(|| format!("--shard {text:?}: expected K/N, such as 0/4"))?;
    let k: usize = k
        .trim()
        .parse()
        .with_context(|| format!("--shard {text:?}: K is not a number"))?;
    let n: usize = n
        .trim()
        .parse()
        .with_context(|| format!("--shard {text:?}: N is not a number"))?;
    if n == 0 || k >= n {
        bail!("--shard {text:?}: need 0 <= K < N");
    }
    Ok((k, n))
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

    /// Caught: `run --seed -1` got clap's tip "use '-- -1'".
    #[test]
    fn a_seed_is_a_whole_number_up_to_u64_max() {
        assert_eq!(seed("0"), Ok(0));
        assert_eq!(seed("18446744073709551615"), Ok(u64::MAX));
        for bad in ["-1", "1.5", "18446744073709551616", "x", ""] {
            let e = seed(bad).unwrap_err();
            assert!(
                e.contains("non-negative whole number, at most 18446744073709551615"),
                "{bad}: {e}"
            );
        }
    }

    /// Caught: `validate --seeds 4000000000` tried to allocate 32 GB.
    #[test]
    fn a_count_beyond_its_cap_is_refused_naming_flag_value_and_range() {
        let e = count_within(
            "--seeds",
            4_000_000_000,
            MAX_VALIDATE_SEEDS,
            "seeds per experiment",
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "--seeds 4000000000: must be in [1, 1000] (seeds per experiment)"
        );
        assert!(count_within("--seeds", 0, 1000, "x").is_err());
        assert!(count_within("--seeds", 1000, 1000, "x").is_ok());
    }
}
