//! How visible the window borders of a long clip are: the change of joint velocity across each
//! border against the clip's median frame-to-frame velocity change.

use stylemotion_motion::Vec3;

/// Velocity changes in the units of the positions per frame².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BorderJump {
    /// Mean over borders of the larger velocity change of the two frame triples spanning it.
    pub border: f64,
    /// Median over the clip of the velocity change.
    pub median: f64,
    /// `border / median`: about 1 when the borders cannot be told apart from the rest.
    pub ratio: f64,
}

/// The joints' mean velocity change |p(f+1) − 2p(f) + p(f−1)| at every inner frame f of a clip,
/// `positions[f * joints + j]`: element k is frame k + 1. Empty below 3 frames.
pub fn velocity_changes(positions: &[Vec3], joints: usize) -> Vec<f64> {
    let frames = positions.len() / joints.max(1);
    let p = |g: usize, j: usize| positions[g * joints + j];
    (1..frames.saturating_sub(1))
        .map(|f| (0..joints).map(|j| (p(f + 1, j) - p(f, j) * 2.0 + p(f - 1, j)).norm()).sum::<f64>() / joints as f64)
        .collect()
}

/// The median of a clip's [`velocity_changes`] (the upper one of an even count): the yardstick
/// a border's change is read against. `changes` must not be empty.
pub fn median_change(changes: &[f64]) -> f64 {
    let mut sorted = changes.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted[sorted.len() / 2]
}

/// `positions[f * joints + j]`; `borders` are the frames where the windows' cross-fades begin
/// and end. `None` when the clip has no border or fewer than 3 frames.
pub fn border_jump(positions: &[Vec3], joints: usize, borders: &[usize]) -> Option<BorderJump> {
    border_jump_of(&velocity_changes(positions, joints), borders)
}

/// [`border_jump`] from a clip's [`velocity_changes`]: a border at frame b counts the larger
/// change of frames b − 1 and b (both straddle the border between b − 1 and b).
pub fn border_jump_of(changes: &[f64], borders: &[usize]) -> Option<BorderJump> {
    if changes.is_empty() || borders.is_empty() {
        return None;
    }
    let median = median_change(changes);
    let at = |b: usize| {
        [b.saturating_sub(1), b]
            .into_iter()
            .filter_map(|f| changes.get(f.checked_sub(1)?))
            .fold(0.0f64, |m, &c| m.max(c))
    };
    let border = borders.iter().map(|&b| at(b)).sum::<f64>() / borders.len() as f64;
    Some(BorderJump { border, median, ratio: border / median.max(1e-12) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_in_velocity_stands_out_and_a_smooth_path_does_not() {
        // One joint moving on a parabola-free wave; a kink at frame 20 in the second clip.
        let smooth: Vec<Vec3> = (0..40).map(|f| Vec3::new((f as f64 * 0.2).sin(), 0.0, 0.0)).collect();
        let r = border_jump(&smooth, 1, &[20]).unwrap();
        assert!(r.ratio > 0.5 && r.ratio < 2.0, "{r:?}");
        let kinked: Vec<Vec3> =
            smooth.iter().enumerate().map(|(f, p)| if f >= 20 { *p + Vec3::new(0.5, 0.0, 0.0) } else { *p }).collect();
        let r = border_jump(&kinked, 1, &[20]).unwrap();
        assert!(r.ratio > 5.0, "{r:?}");
        assert!(border_jump(&smooth, 1, &[]).is_none());
    }
}
