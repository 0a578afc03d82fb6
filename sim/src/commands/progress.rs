//! Progress of long work: a bar in a terminal; outside one (a Slurm log, CI, `2> file`)
//! a plain line every [`LOG_EVERY_S`] seconds (or every `PADDYSIM_PROGRESS_S` seconds
//! when that is set), so that a log shows the work is alive and how far it got.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Seconds between progress lines when stderr is not a terminal.
pub const LOG_EVERY_S: u64 = 10;

/// The seconds between progress lines: `PADDYSIM_PROGRESS_S` if it is a number, else
/// [`LOG_EVERY_S`].
fn log_every() -> Duration {
    let s = std::env::var("PADDYSIM_PROGRESS_S")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .unwrap_or(LOG_EVERY_S);
    Duration::from_secs(s)
}

/// Progress over `total` units of work (runs).
pub struct Progress {
    what: String,
    total: u64,
    done: AtomicU64,
    started: Instant,
    bar: Option<ProgressBar>,
    last_line: Mutex<Instant>,
    every: Duration,
}

impl Progress {
    /// Start showing progress over `total` runs of `what`.
    pub fn new(what: &str, total: u64) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(total);
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} runs, {elapsed} elapsed, ETA {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar
        });
        Progress {
            what: what.to_string(),
            total,
            done: AtomicU64::new(0),
            started: Instant::now(),
            bar,
            last_line: Mutex::new(Instant::now()),
            every: log_every(),
        }
    }

    /// One more run done.
    pub fn inc(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(bar) = &self.bar {
            bar.inc(1);
            return;
        }
        let Ok(mut last) = self.last_line.lock() else {
            return;
        };
        if last.elapsed() >= self.every {
            *last = Instant::now();
            eprintln!("{}", self.line(done));
        }
    }

    fn line(&self, done: u64) -> String {
        let elapsed_s = self.started.elapsed().as_secs_f64();
        let eta = if done > 0 && done < self.total {
            format!(
                ", ETA {:.0} s",
                elapsed_s / done as f64 * (self.total - done) as f64
            )
        } else {
            String::new()
        };
        format!(
            "{}: {done}/{} runs, {elapsed_s:.0} s elapsed{eta}",
            self.what, self.total
        )
    }

    /// The work is over: clear the bar, or write the last line.
    pub fn finish(&self) {
        match &self.bar {
            Some(bar) => bar.finish_and_clear(),
            None => eprintln!("{}", self.line(self.done.load(Ordering::Relaxed))),
        }
    }
}
