//! Progress of a long command on stderr (`ballast sweep`): a bar on a terminal, else a line
//! `<what>: K/N <unit>` every 10 %.
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Progress on stderr: a bar on a terminal, else `<what>: K/N <unit>` every 10 %.
pub struct Progress {
    bar: Option<ProgressBar>,
    done: AtomicUsize,
    total: usize,
    what: &'static str,
    unit: &'static str,
    quiet: bool,
    /// Lines are printed only after this much time (quick phases stay silent, so that an
    /// error is the first stderr line).
    after: Option<Instant>,
}

impl Progress {
    pub fn new(
        total: usize,
        what: &'static str,
        unit: &'static str,
        quiet: bool,
        delay: Duration,
    ) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let pb = ProgressBar::new(total as u64);
            if let Ok(st) = ProgressStyle::with_template(&format!(
                "{what}: {{bar:40}} {{pos}}/{{len}} {unit}, {{elapsed}} elapsed, eta {{eta}}"
            )) {
                pb.set_style(st);
            }
            pb
        });
        Progress {
            bar,
            done: AtomicUsize::new(0),
            total,
            what,
            unit,
            quiet,
            after: (!delay.is_zero()).then(|| Instant::now() + delay),
        }
    }

    pub fn inc(&self) {
        let k = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(pb) = &self.bar {
            pb.inc(1);
        } else if !self.quiet && self.after.is_none_or(|t| Instant::now() >= t) {
            // every 10 %: when k crosses a multiple of total / 10
            let tenth = |k: usize| k * 10 / self.total.max(1);
            if tenth(k) != tenth(k - 1) || k == self.total {
                eprintln!("{}: {k}/{} {}", self.what, self.total, self.unit);
            }
        }
    }

    pub fn finish(&self) {
        if let Some(pb) = &self.bar {
            pb.finish_and_clear();
        }
    }
}
