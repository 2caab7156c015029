//! How visible the window seams of long clips are, and how much the clips move, read from BVH
//! files: the figures of docs/sampling.md, "Seams".
//!
//! ```sh
//! stylemotion sample --content walk --style elderly -n 8 --frames 300 --no-postprocess --no-preview --out gen
//! cargo run --release -p stylemotion-generate --example seams -- 32 8 gen/*.bvh
//! # Real takes have no windows: every offset of the same grid is scored.
//! cargo run --release -p stylemotion-generate --example seams -- 32 8 --every-offset \
//!     ../shared/data/bandai-namco/dataset-2/data/dataset-2_walk_elderly_*.bvh
//! ```
//!
//! Per set of files: `border_jump` at both ends of every cross-fade of the sampler's window plan
//! (`Plan::borders`), against each clip's median velocity change; the grid profile, the velocity
//! change averaged over every frame at the same place in the grid (frame mod window − overlap),
//! each clip's normalised by its median and pooled, its largest value against its mean (1: no place
//! in the grid stands out); and the joints' mean speed in the file's units per frame.

use std::process::ExitCode;

use stylemotion_generate::jump::{border_jump_of, median_change, velocity_changes};
use stylemotion_generate::windows::Plan;
use stylemotion_motion::kinematics::world_positions;
use stylemotion_motion::{read_bvh, Motion};

struct Args {
    window: usize,
    overlap: usize,
    every_offset: bool,
    files: Vec<String>,
}

fn parse_args() -> Result<Args, String> {
    let usage = "usage: seams WINDOW OVERLAP [--every-offset] FILE.bvh...";
    let mut rest: Vec<String> = std::env::args().skip(1).collect();
    let every_offset = rest.iter().any(|a| a == "--every-offset");
    rest.retain(|a| a != "--every-offset");
    if rest.len() < 3 {
        return Err(usage.into());
    }
    let number =
        |s: &str, what: &str| s.parse::<usize>().map_err(|_| format!("{what}: `{s}` is not a frame count ({usage})"));
    let (window, overlap) = (number(&rest[0], "WINDOW")?, number(&rest[1], "OVERLAP")?);
    if overlap >= window {
        return Err(format!("the overlap ({overlap}) must be shorter than the window ({window})"));
    }
    Ok(Args { window, overlap, every_offset, files: rest[2..].to_vec() })
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

fn run(args: &Args) -> Result<(), String> {
    let advance = args.window - args.overlap;
    let (mut ratios, mut speeds) = (Vec::new(), Vec::new());
    let (mut phase_sum, mut phase_count) = (vec![0.0; advance], vec![0usize; advance]);
    for file in &args.files {
        let bvh = read_bvh(std::path::Path::new(file)).map_err(|e| e.to_string())?;
        let motion = Motion::from_bvh(&bvh);
        let joints = motion.skeleton.len();
        let positions = world_positions(&motion);
        let changes = velocity_changes(&positions, joints);
        if changes.is_empty() {
            return Err(format!("{file}: fewer than 3 frames"));
        }
        let frames = motion.frames();
        let borders = Plan::new(frames, args.window, args.overlap).map_err(|e| format!("{file}: {e}"))?.borders();
        let offsets = if args.every_offset { 0..advance } else { 0..1 };
        for o in offsets {
            let shifted: Vec<usize> = borders.iter().map(|b| b + o).filter(|&b| b + 1 < frames).collect();
            ratios.extend(border_jump_of(&changes, &shifted).map(|j| j.ratio));
        }
        let typical = median_change(&changes).max(1e-12);
        for (k, c) in changes.iter().enumerate() {
            phase_sum[(k + 1) % advance] += c / typical;
            phase_count[(k + 1) % advance] += 1;
        }
        let travelled: f64 = positions
            .windows(2 * joints)
            .step_by(joints)
            .flat_map(|pair| {
                let (now, next) = pair.split_at(joints);
                now.iter().zip(next).map(|(p, q)| (*q - *p).norm())
            })
            .sum();
        speeds.push(travelled / ((frames - 1) * joints) as f64);
    }
    if ratios.is_empty() {
        return Err(format!("no file is longer than one window of {} frames: there are no seams", args.window));
    }
    let profile: Vec<f64> =
        phase_sum.iter().zip(&phase_count).filter(|(_, &n)| n > 0).map(|(s, &n)| s / n as f64).collect();
    let peak = profile.iter().cloned().fold(0.0, f64::max);
    let (lowest, highest) = ratios.iter().fold((f64::MAX, 0.0f64), |(lo, hi), &r| (lo.min(r), hi.max(r)));
    println!(
        "{} files, window {} overlap {}{}: seams {:.2} ({:.2}–{:.2}) × the median velocity change, grid profile \
         {:.2}, joints' mean speed {:.3} per frame",
        args.files.len(),
        args.window,
        args.overlap,
        if args.every_offset { " at every offset" } else { "" },
        mean(&ratios),
        lowest,
        highest,
        peak / mean(&profile),
        mean(&speeds)
    );
    Ok(())
}

fn main() -> ExitCode {
    match parse_args().and_then(|args| run(&args)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
