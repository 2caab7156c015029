//! Resampling a clip to another frame rate: rotations by slerp, translations linearly.

use crate::motion::Motion;

/// The clip at `fps` frames per second, covering the same time span. Integer ratios
/// (120 → 30) pick source frames exactly; others interpolate between the two nearest frames.
pub fn resample(motion: &Motion, fps: f64) -> Motion {
    let src_fps = nominal_fps(motion.fps());
    let frames = motion.frames();
    // Rates that print as the same whole number are the same rate: no resampling.
    if frames == 0 || (src_fps - nominal_fps(fps)).abs() < 1e-9 {
        return Motion { frame_time: 1.0 / fps, ..motion.clone() };
    }
    let n = motion.skeleton.len();
    let span = (frames - 1) as f64 / src_fps;
    let out_frames = (span * fps + 1e-6).floor() as usize + 1;
    let mut rotations = Vec::with_capacity(out_frames * n);
    let mut translations = Vec::with_capacity(out_frames * n);
    for k in 0..out_frames {
        let x = k as f64 * src_fps / fps;
        let nearest = x.round();
        let (i, t) = if (x - nearest).abs() < 1e-6 { (nearest as usize, 0.0) } else { (x.floor() as usize, x.fract()) };
        let i = i.min(frames - 1);
        let i1 = (i + 1).min(frames - 1);
        for j in 0..n {
            if t == 0.0 {
                rotations.push(motion.rotation(i, j));
                translations.push(motion.translation(i, j));
            } else {
                rotations.push(motion.rotation(i, j).slerp(motion.rotation(i1, j), t));
                translations.push(motion.translation(i, j).lerp(motion.translation(i1, j), t));
            }
        }
    }
    Motion { skeleton: motion.skeleton.clone(), frame_time: 1.0 / fps, rotations, translations }
}

/// BVH files print the frame time rounded (`0.008333` for 120 fps): a rate within 0.05 % of a
/// whole number is taken to be that number, so that 120 → 30 picks every fourth frame exactly.
pub fn nominal_fps(fps: f64) -> f64 {
    let r = fps.round();
    if r > 0.0 && (fps - r).abs() <= 5e-4 * r {
        r
    } else {
        fps
    }
}

/// The clip at `fps` with exactly `frames` frames: [`resample`], then the last frame held (or
/// frames dropped) to make up the count, for a clip that must line up with another frame by frame.
pub fn resample_to_frames(motion: &Motion, fps: f64, frames: usize) -> Motion {
    let mut out = resample(motion, fps);
    let n = out.skeleton.len();
    let have = out.frames();
    if have == 0 || n == 0 {
        return out;
    }
    out.rotations.truncate(frames.min(have) * n);
    out.translations.truncate(frames.min(have) * n);
    for _ in have..frames {
        let (r, t) =
            (out.rotations[(have - 1) * n..have * n].to_vec(), out.translations[(have - 1) * n..have * n].to_vec());
        out.rotations.extend(r);
        out.translations.extend(t);
    }
    out
}
