//! Every window's dynamics features, as `eval --dynamics-table` writes them to `dynamics.csv`:
//! the rows behind the dynamics FID, so that its gap can be taken apart elsewhere (by content,
//! by joint, by speed / acceleration / jerk) without re-running the protocol.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::{EvalError, Result};

/// Which set a row belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DynamicsSet {
    /// Every real test window, once (repeat 0): what each repeat's sets are compared with.
    Test,
    /// The label-matched floor's training windows of a repeat.
    Floor,
    /// The network's output.
    Generated,
    /// The same clips after post-processing.
    PostProcessed,
}

impl DynamicsSet {
    pub fn name(self) -> &'static str {
        match self {
            Self::Test => "test",
            Self::Floor => "floor",
            Self::Generated => "generated",
            Self::PostProcessed => "post-processed",
        }
    }
}

/// Rows of `3 × joints` features with the set, repeat and (content, style) of each.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DynamicsTable {
    /// `{joint}_speed`, `{joint}_acceleration` and `{joint}_jerk` for each joint, in the
    /// features' order (`metrics::dynamics_features`).
    pub columns: Vec<String>,
    rows: Vec<(DynamicsSet, usize, usize, usize)>,
    values: Vec<f32>,
}

impl DynamicsTable {
    pub fn new(joints: &[String]) -> Self {
        let columns =
            joints.iter().flat_map(|j| ["speed", "acceleration", "jerk"].map(|f| format!("{j}_{f}"))).collect();
        Self { columns, ..Self::default() }
    }

    /// Appends the rows of one set of one repeat, `values` row-major, one label per row.
    pub fn push(&mut self, set: DynamicsSet, repeat: usize, labels: &[(usize, usize)], values: &[f32]) {
        let d = self.columns.len();
        assert_eq!(values.len(), labels.len() * d, "one row of {d} features per label");
        self.rows.extend(labels.iter().map(|&(c, s)| (set, repeat, c, s)));
        self.values.extend_from_slice(values);
    }

    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// CSV text: `set,repeat,content,style` then the feature columns, labels by name.
    pub fn to_csv(&self, contents: &[String], styles: &[String]) -> String {
        let d = self.columns.len();
        let mut out = String::from("set,repeat,content,style");
        for c in &self.columns {
            out.push(',');
            out.push_str(c);
        }
        out.push('\n');
        for (i, &(set, repeat, c, s)) in self.rows.iter().enumerate() {
            let _ = write!(out, "{},{repeat},{},{}", set.name(), contents[c], styles[s]);
            for v in &self.values[i * d..(i + 1) * d] {
                let _ = write!(out, ",{v:.5}");
            }
            out.push('\n');
        }
        out
    }

    /// Writes [`Self::to_csv`] to `path`, naming it on failure.
    pub fn write_csv(&self, path: &Path, contents: &[String], styles: &[String]) -> Result<()> {
        std::fs::write(path, self.to_csv(contents, styles)).map_err(EvalError::io("writing", path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_csv_names_each_rows_set_and_labels_and_keeps_the_features_in_order() {
        let mut table = DynamicsTable::new(&["Hips".into(), "Head".into()]);
        table.push(DynamicsSet::Test, 0, &[(1, 0)], &[0.5, 1.0, 1.5, -2.0, -1.0, 0.25]);
        table.push(DynamicsSet::PostProcessed, 2, &[(0, 1), (1, 1)], &[0.0; 12]);
        let csv = table.to_csv(&["walk".into(), "run".into()], &["angry".into(), "proud".into()]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "set,repeat,content,style,Hips_speed,Hips_acceleration,Hips_jerk,Head_speed,Head_acceleration,Head_jerk"
        );
        assert_eq!(lines[1], "test,0,run,angry,0.50000,1.00000,1.50000,-2.00000,-1.00000,0.25000");
        assert!(lines[2].starts_with("post-processed,2,walk,proud,0.00000"), "{}", lines[2]);
        assert!(lines[3].starts_with("post-processed,2,run,proud,"), "{}", lines[3]);
        assert_eq!(lines.len(), 4);
        assert_eq!(table.len(), 3);
    }
}
