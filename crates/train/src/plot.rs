//! The loss curve of a run as a PNG: every switched-on term against the step, log-scaled, with
//! decade grid lines and a legend. Drawn pixel by pixel (see [`stylemotion_preview::chart`]).

use crate::error::Result;
use stylemotion_preview::chart::{Chart, Rgb, ADVANCE};

use crate::metrics::Record;

const W: usize = 900;
const H: usize = 500;
const LEFT: usize = 70;
const RIGHT: usize = 260;
const TOP: usize = 20;
const BOTTOM: usize = 40;

/// One colour per term of [`crate::metrics::terms`], in its order (total last, in black).
const COLOURS: [Rgb; crate::metrics::TERM_COUNT] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
    [255, 187, 120],
    [152, 223, 138],
    [197, 176, 213],
    [0, 0, 0],
];

/// The loss curve of `records` as PNG bytes (a blank frame when there is nothing to plot).
pub fn plot_losses(records: &[Record]) -> Result<Vec<u8>> {
    let mut canvas = Chart::new(W, H);
    let names = crate::metrics::terms(&Default::default()).map(|(name, _)| name);
    let series: Vec<(&str, Vec<(u64, f64)>)> = names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let points = records
                .iter()
                .map(|r| (r.step, crate::metrics::terms(&r.losses())[i].1 as f64))
                .filter(|(_, v)| v.is_finite() && *v > 0.0)
                .collect();
            (*name, points)
        })
        .collect();
    let values = series.iter().flat_map(|(_, p)| p.iter().map(|(_, v)| v.log10()));
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let (plot_w, plot_h) = ((W - LEFT - RIGHT) as f64, (H - TOP - BOTTOM) as f64);
    let grey = [200, 200, 200];
    let dark = [60, 60, 60];
    canvas.line((LEFT as i64, TOP as i64), (LEFT as i64, (H - BOTTOM) as i64), dark);
    canvas.line((LEFT as i64, (H - BOTTOM) as i64), ((W - RIGHT) as i64, (H - BOTTOM) as i64), dark);
    if !lo.is_finite() {
        return Ok(canvas.png()?);
    }
    let (lo, hi) = (lo.floor(), hi.ceil().max(lo.floor() + 1.0));
    let first = records.first().map_or(0, |r| r.step) as f64;
    let last = records.last().map_or(1, |r| r.step).max(first as u64 + 1) as f64;
    let px = |step: u64| LEFT as i64 + ((step as f64 - first) / (last - first) * plot_w).round() as i64;
    let py = |v: f64| TOP as i64 + ((hi - v.log10()) / (hi - lo) * plot_h).round() as i64;
    for decade in lo as i64..=hi as i64 {
        let y = py(10f64.powi(decade as i32));
        canvas.line((LEFT as i64, y), ((W - RIGHT) as i64, y), grey);
        canvas.text(8, y - 7, &format!("1e{decade}"), 2, dark);
    }
    for i in 0..=4 {
        let step = (first + (last - first) * i as f64 / 4.0).round() as u64;
        let x = px(step);
        canvas.line((x, (H - BOTTOM) as i64), (x, (H - BOTTOM + 5) as i64), dark);
        let label = step.to_string();
        canvas.text(x - (label.len() * ADVANCE) as i64, (H - BOTTOM + 10) as i64, &label, 2, dark);
    }
    let mut legend_y = TOP as i64;
    for (i, (name, points)) in series.iter().enumerate().filter(|(_, (_, p))| !p.is_empty()) {
        let colour = COLOURS[i];
        for pair in points.windows(2) {
            canvas.line((px(pair[0].0), py(pair[0].1)), (px(pair[1].0), py(pair[1].1)), colour);
        }
        let x = (W - RIGHT + 12) as i64;
        for d in 0..3 {
            canvas.line((x, legend_y + 6 + d), (x + 20, legend_y + 6 + d), colour);
        }
        canvas.text(x + 28, legend_y, &name.replace('_', " "), 2, dark);
        legend_y += 22;
    }
    Ok(canvas.png()?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use stylemotion_model::StepLosses;

    #[test]
    fn draws_a_decodable_png_with_the_curves() {
        let records: Vec<Record> = (1..=50)
            .map(|s| {
                let l = StepLosses { noise: 1.0 / s as f32, total: 2.0 / s as f32, ..Default::default() };
                Record::new(s, &l, 0.0)
            })
            .collect();
        let bytes = plot_losses(&records).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (W as u32, H as u32));
        // The first series' colour appears: the noise curve was drawn.
        let has = |c: Rgb| buf.chunks_exact(3).any(|p| p == c);
        assert!(has(COLOURS[0]) && has(COLOURS[crate::metrics::TERM_COUNT - 1]), "the noise and total curves");
        assert!(!has(COLOURS[1]), "a term that is off (zero) must not be drawn");
        // Nothing to plot still gives a valid image.
        assert!(plot_losses(&[]).unwrap().starts_with(b"\x89PNG"));
    }
}
