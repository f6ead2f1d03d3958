//! Progress bars, silenced by `--quiet` (and when stderr is not a terminal, by indicatif).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` units with a message, or a hidden one.
pub fn bar(len: u64, message: &str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template("{msg:>14} [{bar:30}] {pos}/{len} {per_sec} eta {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(message.to_string());
    bar
}
