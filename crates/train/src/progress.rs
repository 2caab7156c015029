//! The progress bar: step, each loss term, steps/s and ETA. Hidden when stderr is not a
//! terminal (logs and tests), where a plain line per checkpoint stands in for it.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use stylemotion_model::StepLosses;

use crate::metrics::terms;

/// The terms worth showing: those that are switched on (non-zero). Small terms (the geometric
/// ones are 1e-5 m²) in scientific notation, so they do not read as 0.
pub fn describe(l: &StepLosses) -> String {
    terms(l)
        .iter()
        .filter(|(name, v)| *v != 0.0 || *name == "total")
        .map(|(name, v)| if v.abs() >= 1e-3 { format!("{name} {v:.4}") } else { format!("{name} {v:.2e}") })
        .collect::<Vec<_>>()
        .join(" ")
}

pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A bar from `done` to `total` steps; `show` false hides it.
    pub fn new(done: u64, total: u64, show: bool) -> Self {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        if !show {
            bar.set_draw_target(ProgressDrawTarget::hidden());
        }
        bar.set_style(
            ProgressStyle::with_template("{pos}/{len} [{bar:30}] {per_sec} ETA {eta} {msg}")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        bar.set_position(done);
        bar.reset_eta();
        Self { bar }
    }

    pub fn step(&self, step: u64, losses: &StepLosses) {
        self.bar.set_message(describe(losses));
        self.bar.set_position(step);
    }

    /// A line that stays above the bar (or goes to stderr when the bar is hidden).
    pub fn note(&self, line: &str) {
        if self.bar.is_hidden() {
            eprintln!("{line}");
        } else {
            self.bar.println(line);
        }
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_terms_show_in_scientific_notation_and_off_terms_not_at_all() {
        let l = StepLosses { noise: 0.0422, joint_acceleration: 1.25e-5, total: 0.3, ..Default::default() };
        assert_eq!(describe(&l), "noise 0.0422 joint_acceleration 1.25e-5 total 0.3000");
    }
}
