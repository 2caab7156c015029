//! What the classifiers see: a window's raw feature rows normalised with the classifiers' own
//! statistics, rotations and root channels only, channels-first. Contacts are left out: they are
//! a derived label, and a model's predicted contacts should not decide its recognition scores.

use stylemotion_data::representation::{FrameLayout, ROOT_CHANNELS};
use stylemotion_data::stats::NormStats;

/// Input channels of a classifier for `layout`.
pub fn channels(layout: &FrameLayout) -> usize {
    layout.rotations + ROOT_CHANNELS
}

/// Appends the `[channels, frames]` input of one window, given as `frames × width` raw rows;
/// `rotations_only` holds the root channels at their normalised mean, 0.
pub fn push_window(rows: &[f32], layout: &FrameLayout, stats: &NormStats, rotations_only: bool, out: &mut Vec<f32>) {
    let width = layout.width();
    let frames = rows.len() / width;
    let c = channels(layout);
    let start = out.len();
    out.resize(start + c * frames, 0.0);
    let mut row = vec![0.0f32; width];
    for (f, raw) in rows.chunks_exact(width).enumerate() {
        row.copy_from_slice(raw);
        stats.normalise(&mut row);
        for (ch, v) in row[..c].iter().enumerate() {
            out[start + ch * frames + f] = if rotations_only && ch >= layout.rotations { 0.0 } else { *v };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalises_and_transposes_without_contacts() {
        let layout = FrameLayout { rotations: 1 };
        let stats = NormStats { mean: vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], std: vec![2.0; 9] };
        let rows: Vec<f32> = (0..18).map(|v| v as f32).collect();
        let mut out = Vec::new();
        push_window(&rows, &layout, &stats, false, &mut out);
        // Channel 0 over the two frames, then the four root channels; contacts dropped.
        assert_eq!(out, vec![-0.5, 4.0, 0.5, 5.0, 1.0, 5.5, 1.5, 6.0, 2.0, 6.5]);
        // Rotations only: the root channels at their mean.
        let mut only = Vec::new();
        push_window(&rows, &layout, &stats, true, &mut only);
        assert_eq!(only, vec![-0.5, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    }
}
