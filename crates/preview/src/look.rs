//! The colours of a preview, shared by the GIF renderer and its palette: a light floor that fades
//! into the background with distance, left limbs blue and right limbs orange (paler the farther
//! they are from the camera), planted feet red.

use stylemotion_motion::Side;

pub type Rgb = [u8; 3];

pub const BACKGROUND: Rgb = [247, 247, 243];
const FLOOR_A: Rgb = [230, 228, 220];
const FLOOR_B: Rgb = [220, 218, 209];
const FLOOR_LINE: Rgb = [200, 198, 189];
pub const SHADOW: Rgb = [196, 194, 186];
pub const PATH_PAST: Rgb = [110, 120, 150];
pub const PATH_AHEAD: Rgb = [170, 176, 196];
pub const FOOTPRINT: Rgb = [222, 160, 150];
pub const CONTACT: Rgb = [215, 30, 30];
pub const TEXT: Rgb = [40, 40, 52];
pub const DIVIDER: Rgb = [160, 160, 160];

const LEFT: Rgb = [30, 110, 200];
const RIGHT: Rgb = [225, 115, 30];
const CENTRE: Rgb = [60, 60, 78];
const HEAD: Rgb = [118, 118, 138];

/// Steps of the floor's fade into the background, and of a limb's fade with depth.
pub const FLOOR_LEVELS: usize = 6;
pub const DEPTH_LEVELS: usize = 4;
/// How much of the background the farthest limbs take on.
const FAR_FADE: f64 = 0.5;

/// A floor pixel: tile 0 or 1 of the checkerboard, covered by a line between tiles in `halves`
/// halves (0 none, 1 half, 2 whole), at fade `level` (0 near, [`FLOOR_LEVELS`] the background).
pub fn floor(tile: usize, halves: usize, level: usize) -> Rgb {
    let base = if tile == 0 { FLOOR_A } else { FLOOR_B };
    let covered = mix(base, FLOOR_LINE, halves.min(2) as f64 / 2.0);
    mix(covered, BACKGROUND, level.min(FLOOR_LEVELS) as f64 / FLOOR_LEVELS as f64)
}

/// What a part of the figure is, for its colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Limb(Option<Side>),
    Head,
}

/// Fill and edge colours of a part at depth `level` (0 nearest, `DEPTH_LEVELS - 1` farthest).
pub fn part(part: Part, level: usize) -> (Rgb, Rgb) {
    let base = match part {
        Part::Limb(Some(Side::Left)) => LEFT,
        Part::Limb(Some(Side::Right)) => RIGHT,
        Part::Limb(None) => CENTRE,
        Part::Head => HEAD,
    };
    let fade = FAR_FADE * level.min(DEPTH_LEVELS - 1) as f64 / (DEPTH_LEVELS - 1) as f64;
    let fill = mix(base, BACKGROUND, fade);
    let edge = mix(mix(base, [0, 0, 0], 0.45), BACKGROUND, fade);
    (fill, edge)
}

/// `a` moved `t` of the way to `b`.
pub fn mix(a: Rgb, b: Rgb, t: f64) -> Rgb {
    std::array::from_fn(|i| (a[i] as f64 + (b[i] as f64 - a[i] as f64) * t).round() as u8)
}

/// Every colour the renderer draws exactly, the most common first.
pub fn colours() -> Vec<Rgb> {
    let mut out = vec![BACKGROUND];
    for level in 0..FLOOR_LEVELS {
        for tile in 0..2 {
            out.extend((0..3).map(|halves| floor(tile, halves, level)));
        }
    }
    out.extend([SHADOW, PATH_PAST, PATH_AHEAD, FOOTPRINT, CONTACT, TEXT, DIVIDER]);
    for p in [Part::Limb(Some(Side::Left)), Part::Limb(Some(Side::Right)), Part::Limb(None), Part::Head] {
        for level in 0..DEPTH_LEVELS {
            let (fill, edge) = part(p, level);
            out.extend([fill, edge]);
        }
    }
    out
}

/// The colours that smoothed edges fall between: the figure's, the marks' and the text's against
/// the background and the near floor, and each fill against its edge.
pub fn edge_blends() -> Vec<Rgb> {
    let grounds = [BACKGROUND, floor(0, 0, 0), floor(1, 0, 0), SHADOW];
    let mut fronts = vec![PATH_PAST, PATH_AHEAD, FOOTPRINT, CONTACT, TEXT];
    let mut out = Vec::new();
    for p in [Part::Limb(Some(Side::Left)), Part::Limb(Some(Side::Right)), Part::Limb(None), Part::Head] {
        for level in 0..DEPTH_LEVELS {
            let (fill, edge) = part(p, level);
            fronts.push(edge);
            out.push(mix(fill, edge, 0.5));
        }
    }
    for front in fronts {
        for ground in grounds {
            out.push(mix(front, ground, 0.5));
        }
    }
    for front in [TEXT, CONTACT] {
        for ground in grounds {
            out.extend([mix(front, ground, 0.25), mix(front, ground, 0.75)]);
        }
    }
    out
}
