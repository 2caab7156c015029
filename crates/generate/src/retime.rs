//! The input's route at the restyled motion's own pace: transfer keeps the ground path of the
//! input (the same curve on the floor, the same facing along it) but walks it at the speed the
//! root head predicts for the new style, so legs and path agree (an elderly walk covers less of the
//! route in the same time). Root channels are the representation's raw ones per frame: planar
//! step to the next frame in the heading frame (x, z), heading change, pelvis height.

/// One frame's root channels: step x, step z, heading change, height.
pub type RootRow = [f64; 4];

/// The route's positions and headings, integrated as the decoder does (from the origin,
/// heading 0): `frames + 1` entries.
fn integrate(route: &[RootRow]) -> (Vec<[f64; 2]>, Vec<f64>) {
    let (mut pos, mut heading) = (vec![[0.0f64, 0.0]], vec![0.0f64]);
    for r in route {
        let (p, h) = (*pos.last().expect("a start"), *heading.last().expect("a start"));
        let (s, c) = h.sin_cos();
        pos.push([p[0] + r[0] * c + r[1] * s, p[1] - r[0] * s + r[1] * c]);
        heading.push(h + r[2]);
    }
    (pos, heading)
}

/// `route` re-timed to `pace`'s planar speed, with `pace`'s heights; `None` when the route is
/// shorter than `min_length` (a clip that stays in place has no route to follow).
pub fn retime_root(route: &[RootRow], pace: &[RootRow], min_length: f64) -> Option<Vec<RootRow>> {
    let frames = route.len().min(pace.len());
    if frames == 0 {
        return None;
    }
    let (pos, heading) = integrate(&route[..frames]);
    let mut along = vec![0.0];
    for w in pos.windows(2) {
        along.push(along.last().expect("a start") + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
    }
    let total = *along.last().expect("a start");
    if total < min_length {
        return None;
    }
    // Position and heading at arc length `l`: interpolated on the route, or carried on along its
    // last direction beyond its end.
    let at = |l: f64| -> ([f64; 2], f64) {
        if l >= total {
            let k = (1..=frames).rev().find(|&k| along[k] > along[k - 1]).unwrap_or(frames);
            let step = along[k] - along[k - 1];
            let dir = [(pos[k][0] - pos[k - 1][0]) / step, (pos[k][1] - pos[k - 1][1]) / step];
            let extra = l - total;
            return ([pos[frames][0] + dir[0] * extra, pos[frames][1] + dir[1] * extra], heading[frames]);
        }
        let k = along.partition_point(|&a| a <= l).clamp(1, frames) - 1;
        let span = along[k + 1] - along[k];
        let u = if span > 0.0 { (l - along[k]) / span } else { 0.0 };
        let lerp = |a: f64, b: f64| a + u * (b - a);
        ([lerp(pos[k][0], pos[k + 1][0]), lerp(pos[k][1], pos[k + 1][1])], lerp(heading[k], heading[k + 1]))
    };
    let mut travelled = vec![0.0];
    for p in &pace[..frames] {
        travelled.push(travelled.last().expect("a start") + p[0].hypot(p[1]));
    }
    let points: Vec<([f64; 2], f64)> = travelled.iter().map(|&l| at(l)).collect();
    Some(
        (0..frames)
            .map(|f| {
                let ((p, h), (q, g)) = (points[f], points[f + 1]);
                let (d0, d1) = (q[0] - p[0], q[1] - p[1]);
                let (s, c) = h.sin_cos();
                // The inverse of `integrate`'s rotation: the step in the heading frame.
                [d0 * c - d1 * s, d0 * s + d1 * c, g - h, pace[f][3]]
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_route_walked_at_half_the_pace_covers_half_of_it() {
        // 10 frames straight ahead at 2 units per frame; the pace is 1 unit per frame.
        let route = vec![[0.0, 2.0, 0.0, 90.0]; 10];
        let pace = vec![[0.3, 0.954, 0.05, 85.0]; 10];
        let speed = 0.3f64.hypot(0.954);
        let out = retime_root(&route, &pace, 1.0).unwrap();
        for r in &out {
            assert!((r[0]).abs() < 1e-9 && (r[1] - speed).abs() < 1e-9 && r[2].abs() < 1e-12, "{r:?}");
            assert_eq!(r[3], 85.0, "the pace's heights");
        }
        let (pos, _) = integrate(&out);
        assert!((pos[10][1] - 10.0 * speed).abs() < 1e-9);
    }

    #[test]
    fn a_curved_route_keeps_its_curve_at_another_pace() {
        // A quarter circle: 20 frames, each turning by π/40 after a step of 1.
        let turn = std::f64::consts::FRAC_PI_2 / 20.0;
        let route = vec![[0.0, 1.0, turn, 90.0]; 20];
        let (route_pos, route_heading) = integrate(&route);
        // Twice the pace: frame f is where the route was at frame 2f, facing as it faced there.
        let out = retime_root(&route, &vec![[0.0, 2.0, 0.0, 90.0]; 20], 1.0).unwrap();
        let (pos, heading) = integrate(&out);
        for f in 0..=10 {
            let (a, b) = (pos[f], route_pos[2 * f]);
            assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9, "frame {f}: {a:?} vs {b:?}");
            assert!((heading[f] - route_heading[2 * f]).abs() < 1e-9);
        }
        // Past the route's end it carries on along the last step's direction.
        let last = [route_pos[20][0] - route_pos[19][0], route_pos[20][1] - route_pos[19][1]];
        let beyond = [pos[12][0] - pos[11][0], pos[12][1] - pos[11][1]];
        assert!((beyond[0] - 2.0 * last[0]).abs() < 1e-9 && (beyond[1] - 2.0 * last[1]).abs() < 1e-9);
        // At its own pace the route is unchanged.
        let same = retime_root(&route, &route, 1.0).unwrap();
        for (a, b) in same.iter().zip(&route) {
            assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9), "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn a_clip_that_stays_in_place_has_no_route() {
        assert_eq!(retime_root(&[[0.001, 0.0, 0.0, 90.0]; 30], &[[0.0, 1.0, 0.0, 90.0]; 30], 1.0), None);
    }
}
