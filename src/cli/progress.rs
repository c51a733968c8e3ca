//! Progress on stderr while a long command works: a bar on a terminal; in
//! a plain log (CI, a file, a pipe) one line per finished item — a law, a
//! task, a case — with its count and its own time, as cargo and pytest
//! print; nothing with `--quiet`. Lines go to stderr, so stdout keeps only
//! the results.

use indicatif::ProgressBar;
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};

pub struct Progress {
    bar: Option<ProgressBar>,
    lines: bool,
    total: u64,
    done: AtomicU64,
}

impl Progress {
    /// Progress over `total` items.
    pub fn new(total: u64, quiet: bool) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let bar = (!quiet && terminal).then(|| ProgressBar::new(total));
        Progress { bar, lines: !quiet && !terminal, total, done: AtomicU64::new(0) }
    }

    /// One item finished: its name, what became of it, its own seconds.
    /// Safe to call from worker threads.
    pub fn item(&self, name: &str, outcome: &str, secs: f64) {
        let k = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(bar) = &self.bar {
            bar.set_message(name.to_owned());
            bar.inc(1);
        }
        if self.lines {
            let width = self.total.to_string().len();
            eprintln!("[{k:>width$}/{}] {name}: {outcome} ({secs:.1} s)", self.total);
        }
    }

    /// Clear the bar (the lines stay).
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
