//! Progress of a study on stderr: a bar per stage (drawn only when stderr is a terminal; in CI
//! and pipes it stays hidden) and each note as a line.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps labelled `message`.
pub fn bar(len: u64, message: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template(
            "{msg:>14} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    pb.set_message(message.to_string());
    pb
}

/// The studies' [`thermoreg_studies::Progress`] on stderr.
#[derive(Default)]
pub struct Bars {
    current: Option<ProgressBar>,
}

impl thermoreg_studies::Progress for Bars {
    fn stage(&mut self, name: &str, total: u64) {
        self.finish();
        self.current = Some(bar(total, name));
    }
    fn position(&mut self, done: u64, total: u64) {
        if let Some(pb) = &self.current {
            pb.set_length(total);
            pb.set_position(done);
        }
    }
    fn finish(&mut self) {
        if let Some(pb) = self.current.take() {
            pb.finish_and_clear();
        }
    }
    fn note(&mut self, line: &str) {
        match &self.current {
            Some(pb) => pb.suspend(|| eprintln!("{line}")),
            None => eprintln!("{line}"),
        }
    }
}
