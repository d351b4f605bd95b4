//! Progress on stderr: the one module that draws with `indicatif`. Bars are drawn only when
//! stderr is a terminal, so piped and captured runs see none.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A bar of `len` steps labelled `what`.
pub(crate) fn counter(len: usize, what: &str) -> ProgressBar {
    bar(len, "{msg} [{bar:30}] {pos}/{len} {elapsed}", what)
}

/// The bar of a receding-horizon run: steps flown out of the step limit, with the last
/// re-plan in its message.
pub(crate) fn receding(limit_steps: usize) -> ProgressBar {
    bar(
        limit_steps,
        "receding [{bar:30}] {pos}/{len} steps {elapsed} {msg}",
        "",
    )
}

fn bar(len: usize, template: &str, message: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    if !message.is_empty() {
        bar.set_message(message.to_string());
    }
    bar
}
