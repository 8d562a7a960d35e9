//! Progress bars on a terminal (indicatif), silence otherwise.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use snowscape_core::{Progress, Stage};
use std::io::IsTerminal;

/// One bar per stage; hidden when stderr is not a terminal.
pub struct StageBar {
    bar: ProgressBar,
}

impl StageBar {
    /// A bar labelled with the stage name.
    pub fn new(stage: Stage) -> Self {
        let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden());
        if std::io::stderr().is_terminal() {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.set_style(
            ProgressStyle::with_template("{prefix:>12} [{bar:40}] {percent:>3}% {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(stage.name());
        Self { bar }
    }

    /// Ends the bar, leaving the line in place.
    pub fn finish(self) {
        self.bar.finish();
    }
}

impl Progress for StageBar {
    fn set(&self, fraction: f32) {
        self.bar
            .set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
    }

    fn stop_requested(&self) -> bool {
        crate::interrupt::requested().is_some()
    }
}
