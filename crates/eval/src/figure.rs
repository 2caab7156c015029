//! `per_style_accuracy.png`: the style classifier's accuracy per style, generated next to real,
//! as grouped bars (drawn on a [`stylemotion_preview::chart::Chart`], no plotting library).

use crate::error::Result;
use serde::{Deserialize, Serialize};
use stylemotion_preview::chart::{Chart, Rgb, ADVANCE};

const LEFT: usize = 60;
const RIGHT: usize = 20;
const TOP: usize = 40;
const PLOT_H: usize = 300;
const LABELS_H: usize = 120;
const GROUP: usize = 36;
pub const GENERATED: Rgb = [31, 119, 180];
pub const REAL: Rgb = [255, 127, 14];

/// One style's accuracy, generated and real: a bar pair of the figure and a row of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerStyle {
    pub style: String,
    /// Generated samples of this style over all repeats.
    pub samples: usize,
    pub generated: Option<f64>,
    pub real: Option<f64>,
}

/// The figure as PNG bytes; a style with no sample has no bar.
pub fn per_style_png(styles: &[PerStyle]) -> Result<Vec<u8>> {
    let w = LEFT + RIGHT + GROUP * styles.len().max(4);
    let h = TOP + PLOT_H + LABELS_H;
    let mut c = Chart::new(w, h);
    let (dark, grey) = ([60, 60, 60], [210, 210, 210]);
    let base = (TOP + PLOT_H) as i64;
    let y = |v: f64| base - (v.clamp(0.0, 1.0) * PLOT_H as f64).round() as i64;
    for q in 0..=4 {
        let v = q as f64 / 4.0;
        c.line((LEFT as i64, y(v)), ((w - RIGHT) as i64, y(v)), grey);
        let label = format!("{}%", q * 25);
        c.text(LEFT as i64 - 8 - (label.len() * ADVANCE * 2) as i64, y(v) - 7, &label, 2, dark);
    }
    c.line((LEFT as i64, TOP as i64), (LEFT as i64, base), dark);
    c.line((LEFT as i64, base), ((w - RIGHT) as i64, base), dark);
    for (i, s) in styles.iter().enumerate() {
        let x = (LEFT + 4 + i * GROUP) as i64;
        for (k, (value, colour)) in [(s.generated, GENERATED), (s.real, REAL)].into_iter().enumerate() {
            if let Some(v) = value {
                let x0 = x + (k as i64) * 14;
                c.rect((x0, y(v)), (x0 + 12, base), colour);
            }
        }
        // Names run downwards, one character per line, under their bars.
        for (j, ch) in s.style.chars().enumerate() {
            c.text(x + 11, base + 6 + 8 * j as i64, &ch.to_string(), 1, dark);
        }
    }
    let lx = (w - RIGHT) as i64 - 200;
    for (k, (name, colour)) in [("generated", GENERATED), ("real", REAL)].into_iter().enumerate() {
        let ly = 8 + 16 * k as i64;
        c.rect((lx, ly), (lx + 12, ly + 12), colour);
        c.text(lx + 18, ly, name, 2, dark);
    }
    Ok(c.png()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_in_both_colours() {
        let styles = vec![
            PerStyle { style: "old".into(), samples: 3, generated: Some(0.5), real: Some(1.0) },
            PerStyle { style: "proud".into(), samples: 0, generated: None, real: Some(0.25) },
        ];
        let bytes = per_style_png(&styles).unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut pixels).unwrap();
        assert_eq!(info.height as usize, TOP + PLOT_H + LABELS_H);
        let count = |c: Rgb| pixels.chunks_exact(3).filter(|p| *p == c).count();
        // One generated bar (half height) plus its legend box; two real bars plus the legend box.
        let bar = |v: f64| 13 * ((v * PLOT_H as f64).round() as usize + 1);
        assert_eq!(count(GENERATED), bar(0.5) + 169);
        assert_eq!(count(REAL), bar(1.0) + bar(0.25) + 169);
    }
}
