//! Progress on stderr: the one module that draws with `indicatif`, through the library's
//! [`Observer`]. Bars are drawn only when stderr is a terminal, so piped and captured runs
//! see none.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use uavmilp::observe::Observer;
use uavmilp::receding::Iteration;

/// A bar that counts finished iterations, of any driver.
pub(crate) struct Counter(ProgressBar);

impl Counter {
    /// A bar of `len` iterations labelled `what`.
    pub(crate) fn new(len: usize, what: &str) -> Counter {
        Counter(bar(len, "{msg} [{bar:30}] {pos}/{len} {elapsed}", what))
    }

    /// Removes the bar.
    pub(crate) fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl<D: ?Sized> Observer<D> for Counter {
    fn finished(&self, _index: usize, _detail: &D) {
        self.0.inc(1);
    }
}

/// The bar of a receding-horizon run: steps flown out of the mission's step limit, with the
/// last re-plan in its message.
pub(crate) struct Receding(ProgressBar);

impl Receding {
    /// A bar of `limit_steps` steps.
    pub(crate) fn new(limit_steps: usize) -> Receding {
        Receding(bar(
            limit_steps,
            "receding [{bar:30}] {pos}/{len} steps {elapsed} {msg}",
            "",
        ))
    }

    /// Removes the bar.
    pub(crate) fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl Observer<Iteration> for Receding {
    fn finished(&self, _index: usize, it: &Iteration) {
        self.0.inc(it.steps_flown as u64);
        self.0.set_message(format!(
            "re-plan {}: {:.1} km to go, last solve {:.2} s",
            it.index + 1,
            it.distance_to_go_km,
            it.solve_time_s
        ));
    }
}

/// Each finished iteration's line on stderr (the benchmark's runs).
pub(crate) struct Lines;

impl Observer<str> for Lines {
    fn finished(&self, _index: usize, line: &str) {
        super::outputs::tellln!("{line}");
    }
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
