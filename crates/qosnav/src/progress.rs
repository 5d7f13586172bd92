//! A progress bar on stderr for long runs: drawn only when stderr is a
//! terminal (indicatif hides it otherwise), so logs and CI stay clean.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar over `total` trials with the time left.
pub fn trials_bar(total: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    let style = ProgressStyle::with_template(
        "{msg} [{bar:40}] {pos}/{len} trials, {elapsed_precise} elapsed, about {eta} left",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_message(what.to_string());
    bar
}
