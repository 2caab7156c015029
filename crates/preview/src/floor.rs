//! The floor under the figure: a checkerboard of 1 m tiles with thin lines between them, fixed in
//! the world (so the camera's following shows as the floor moving by), fading into the background
//! with distance from the figure. Drawn at the output resolution, each pixel the floor point its
//! ray meets, with the lines' coverage of the pixel worked out rather than sampled, which costs a
//! quarter of drawing it supersampled.

use stylemotion_motion::Vec3;

use crate::camera::Camera;
use crate::look::{self, Rgb};
use crate::raster::Canvas;
use crate::scene::Scene;

/// Floor tiles, in metres.
const TILE_M: f64 = 1.0;
/// Half the width of the lines between tiles, in metres.
const HALF_LINE_M: f64 = 0.008;
/// The floor is drawn in full up to this far from the figure, and fades out over the next span.
const CLEAR_M: f64 = 1.5;
const FADE_M: f64 = 4.0;
/// An even number of tiles, more than any clip travels, added to floor coordinates so that
/// truncation floors them (and keeps the checkerboard's parity) without a libm call.
const TILE_SHIFT: f64 = (1u64 << 20) as f64;

/// Paints the floor seen by `cam` on `canvas`, faded by distance from `target`; pixels above the
/// horizon are the background.
pub fn draw_floor(canvas: &mut Canvas, cam: &Camera, scene: &Scene, target: Vec3) {
    let upm = scene.units_per_metre;
    let tile = TILE_M * upm;
    let half_line = HALF_LINE_M / TILE_M;
    // The squared distances from the figure at which the floor steps to its next fade level.
    let fades: [f64; look::FLOOR_LEVELS] = std::array::from_fn(|k| {
        let d = (CLEAR_M + FADE_M * (k as f64 + 0.5) / look::FLOOR_LEVELS as f64) * upm;
        d * d
    });
    // shades[tile][line coverage in halves][fade level]
    let shades: [[[Rgb; look::FLOOR_LEVELS]; 3]; 2] =
        std::array::from_fn(|t| std::array::from_fn(|c| std::array::from_fn(|level| look::floor(t, c, level))));
    let (tx, tz) = (target.x(), target.z());
    canvas.fill_rows(|y, row| {
        let (Some((start, step, _)), Some((below, below_step, _))) =
            (cam.floor_row(y, scene.floor), cam.floor_row(y + 1.0, scene.floor))
        else {
            row.fill(look::BACKGROUND);
            return;
        };
        // Plain numbers in the loop: `Vec3`'s methods live in another crate and are not inlined.
        // Floor points in tile units, their step along the row and down to the next row.
        let (u0, v0, du, dv) = (start.x() / tile, start.z() / tile, step.x() / tile, step.z() / tile);
        let (du0_dy, dv0_dy) = (below.x() / tile - u0, below.z() / tile - v0);
        let (ddu_dy, ddv_dy) = (below_step.x() / tile - du, below_step.z() / tile - dv);
        for (x, px) in row.iter_mut().enumerate() {
            let xc = x as f64 + 0.5;
            let (u, v) = (u0 + du * xc, v0 + dv * xc);
            let (dx, dz) = (u * tile - tx, v * tile - tz);
            let d2 = dx * dx + dz * dz;
            let level = fades.iter().map(|&t| (d2 > t) as usize).sum::<usize>();
            if level >= look::FLOOR_LEVELS {
                *px = look::BACKGROUND;
                continue;
            }
            // Half the pixel's extent on the floor, across each family of lines.
            let eu = 0.5 * (du.abs() + (du0_dy + ddu_dy * xc).abs());
            let ev = 0.5 * (dv.abs() + (dv0_dy + ddv_dy * xc).abs());
            let (u, v) = (u + TILE_SHIFT, v + TILE_SHIFT);
            let (iu, iv) = (u as i64, v as i64);
            let (fu, fv) = (u - iu as f64, v - iv as f64);
            let (au, av) = (fu.min(1.0 - fu), fv.min(1.0 - fv));
            let tile_shades = &shades[((iu + iv) & 1) as usize];
            // Most pixels lie inside a tile, clear of both lines.
            if au > half_line + eu && av > half_line + ev {
                *px = tile_shades[0][level];
                continue;
            }
            let line = 1.0 - (1.0 - coverage(au, half_line, eu)) * (1.0 - coverage(av, half_line, ev));
            *px = tile_shades[((line * 2.0 + 0.5) as usize).min(2)][level];
        }
    });
}

/// The share of a pixel `2 · extent` wide whose centre is `distance` from the middle of a line
/// `2 · half` wide that the line covers (all in tile units).
fn coverage(distance: f64, half: f64, extent: f64) -> f64 {
    let e = extent.max(1e-9);
    let overlap = (distance + half).min(e) - (distance - half).max(-e);
    (overlap.max(0.0) / (2.0 * e)).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_coverage_is_the_overlap_of_line_and_pixel() {
        // A pixel wholly inside a wide line, one just beside a thin line, and a thin line
        // through the middle of a wide pixel.
        assert_eq!(coverage(0.0, 1.0, 0.1), 1.0);
        assert_eq!(coverage(0.5, 0.1, 0.2), 0.0);
        assert!((coverage(0.0, 0.1, 0.5) - 0.2).abs() < 1e-12);
    }
}
