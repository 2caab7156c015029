//! Left/right mirroring of a clip across the world's YZ plane (x → −x), with left and right
//! joints swapped by name.
//!
//! Mirroring world positions is easy; mirroring *local rotations* is not, because real rigs give
//! left and right limbs differently oriented local frames (Bandai-Namco's left arm bones point
//! along +X, its right arm bones along −X). For every joint `j` we therefore fit one constant
//! rotation `C_j` that maps the mirror joint's bone vectors onto the reflected bone vectors, and
//! set the mirrored joint's world rotation to `M W_j M C_j` (`M` = the reflection). World
//! positions then mirror exactly, and mirroring twice gives the clip back.

use crate::geom::{Quat, Vec3};
use crate::linalg::symmetric_eigen;
use crate::motion::Motion;
use crate::skeleton::Skeleton;

/// Reflection across the YZ plane applied to a vector.
fn reflect(v: Vec3) -> Vec3 {
    Vec3::new(-v.x(), v.y(), v.z())
}

/// `M R M` for the reflection `M = diag(−1, 1, 1)`: a proper rotation again.
fn reflect_rotation(q: Quat) -> Quat {
    Quat { w: q.w, x: q.x, y: -q.y, z: -q.z }
}

/// The clip mirrored left/right. Joints without a mirror partner mirror onto themselves.
pub fn mirror(motion: &Motion) -> Motion {
    let sk = &motion.skeleton;
    let n = sk.len();
    let pair = sk.mirror_map();
    let fit = frame_corrections(motion, &pair);
    let frames = motion.frames();
    let mut rotations = vec![Quat::IDENTITY; frames * n];
    let mut translations = vec![Vec3::ZERO; frames * n];
    for f in 0..frames {
        for j in 0..n {
            let parent_c = sk.joints[j].parent.map(|p| fit[p]).unwrap_or(Quat::IDENTITY);
            let out = f * n + pair[j];
            rotations[out] = (parent_c.conjugate() * reflect_rotation(motion.rotation(f, j)) * fit[j]).normalized();
            translations[out] = parent_c.conjugate().rotate(reflect(motion.translation(f, j)));
        }
    }
    Motion { skeleton: sk.clone(), frame_time: motion.frame_time, rotations, translations }
}

/// `C_j` for every joint, parents first. A joint keeps its parent's correction when that already
/// maps its children's bones, which keeps chains like the spine free of spurious local rotations.
fn frame_corrections(motion: &Motion, pair: &[usize]) -> Vec<Quat> {
    let sk = &motion.skeleton;
    let bone = |k: usize| motion.translation(0, k);
    let mut fit = vec![Quat::IDENTITY; sk.len()];
    for j in 0..sk.len() {
        // (a, b): the mirror child's bone, and the reflected bone that it must land on.
        let pairs: Vec<(Vec3, Vec3)> = sk
            .children(j)
            .filter(|&k| has_fixed_translation(motion, k) && has_fixed_translation(motion, pair[k]))
            .map(|k| (bone(pair[k]), reflect(bone(k))))
            .filter(|(a, b)| a.norm() > 1e-9 && b.norm() > 1e-9)
            .collect();
        let inherited = sk.joints[j].parent.map(|p| fit[p]).unwrap_or(Quat::IDENTITY);
        fit[j] = if pairs.is_empty() || fits(inherited, &pairs) { inherited } else { best_rotation(&pairs) };
    }
    fit
}

fn has_fixed_translation(motion: &Motion, k: usize) -> bool {
    let first = motion.translation(0, k);
    let tol = 1e-6 * first.norm().max(1.0);
    (1..motion.frames()).all(|f| (motion.translation(f, k) - first).norm() <= tol)
}

fn fits(c: Quat, pairs: &[(Vec3, Vec3)]) -> bool {
    pairs.iter().all(|(a, b)| (c.rotate(*a) - *b).norm() <= 1e-4 * b.norm())
}

/// The rotation that best maps every `a` onto its `b` (Horn's quaternion method), or the minimal
/// rotation between them when all bones are collinear.
fn best_rotation(pairs: &[(Vec3, Vec3)]) -> Quat {
    let spans_plane =
        pairs.iter().any(|(a, _)| pairs.iter().any(|(a2, _)| a.cross(*a2).norm() > 1e-6 * a.norm() * a2.norm()));
    if !spans_plane {
        let (a, b) = pairs.iter().fold((Vec3::ZERO, Vec3::ZERO), |(sa, sb), (a, b)| (sa + *a, sb + *b));
        return minimal_rotation(a, b);
    }
    let mut s = [[0.0; 3]; 3];
    for (a, b) in pairs {
        for (r, row) in s.iter_mut().enumerate() {
            for (c, cell) in row.iter_mut().enumerate() {
                *cell += a.0[r] * b.0[c];
            }
        }
    }
    let [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]] = s;
    let n = [
        sxx + syy + szz,
        syz - szy,
        szx - sxz,
        sxy - syx,
        syz - szy,
        sxx - syy - szz,
        sxy + syx,
        szx + sxz,
        szx - sxz,
        sxy + syx,
        -sxx + syy - szz,
        syz + szy,
        sxy - syx,
        szx + sxz,
        syz + szy,
        -sxx - syy + szz,
    ];
    let (_, vecs) = symmetric_eigen(&n, 4);
    Quat { w: vecs[0], x: vecs[4], y: vecs[8], z: vecs[12] }.normalized()
}

fn minimal_rotation(a: Vec3, b: Vec3) -> Quat {
    let (Some(a), Some(b)) = (a.normalized(), b.normalized()) else {
        return Quat::IDENTITY;
    };
    let axis = a.cross(b);
    let angle = axis.norm().atan2(a.dot(b));
    if axis.norm() > 1e-9 {
        return Quat::from_axis_angle(axis, angle);
    }
    if a.dot(b) > 0.0 {
        return Quat::IDENTITY;
    }
    // Opposite vectors: a half turn about the world-up-most axis perpendicular to `a`.
    let perp = (Vec3::Y - a * a.y()).normalized().or_else(|| (Vec3::Z - a * a.z()).normalized()).unwrap_or(Vec3::X);
    Quat::from_axis_angle(perp, std::f64::consts::PI)
}

/// Checks that a skeleton's left and right sides pair up (each side joint has a partner).
pub fn unpaired_joints(skeleton: &Skeleton) -> Vec<String> {
    let pair = skeleton.mirror_map();
    (0..skeleton.len())
        .filter(|&j| crate::skeleton::side_of(&skeleton.joints[j].name).is_some() && pair[j] == j)
        .map(|j| skeleton.joints[j].name.clone())
        .collect()
}
