//! BVH reader: any hierarchy, any channel layout and rotation order, End Sites, any frame time.
//! Every error names the source and the line, and no input makes it panic.

use std::path::Path;

use super::{Bvh, BvhError};
use crate::geom::Vec3;
use crate::skeleton::{Channel, Joint, Skeleton};

/// Reads and parses a BVH file.
pub fn read_bvh(path: &Path) -> Result<Bvh, BvhError> {
    let bytes = std::fs::read(path).map_err(|e| BvhError::new(path, None, format!("cannot read file: {e}")))?;
    parse_bvh(&String::from_utf8_lossy(&bytes), path)
}

/// Parses BVH text; `source` is used in error messages.
pub fn parse_bvh(text: &str, source: &Path) -> Result<Bvh, BvhError> {
    let mut lines = Lines { iter: text.lines().enumerate(), source, last_line: 0 };
    let skeleton = parse_hierarchy(&mut lines)?;
    parse_motion(&mut lines, skeleton)
}

/// Lines with their 1-based numbers, skipping blank ones.
struct Lines<'a, I> {
    iter: I,
    source: &'a Path,
    last_line: usize,
}

impl<'a, I: Iterator<Item = (usize, &'a str)>> Lines<'a, I> {
    fn next_line(&mut self) -> Option<(usize, &'a str)> {
        for (i, line) in self.iter.by_ref() {
            self.last_line = i + 1;
            if !line.trim().is_empty() {
                return Some((i + 1, line.trim()));
            }
        }
        None
    }

    fn err(&self, line: usize, message: impl Into<String>) -> BvhError {
        BvhError::new(self.source, Some(line), message)
    }

    fn eof(&self, what: &str) -> BvhError {
        self.err(self.last_line.max(1), format!("file ends early: expected {what}"))
    }
}

/// Splits `{` and `}` from neighbouring tokens so that `JOINT Hips{` and `{OFFSET` both parse.
fn tokens(line: &str) -> Vec<&str> {
    let mut out = Vec::new();
    for word in line.split_whitespace() {
        let mut rest = word;
        while !rest.is_empty() {
            match rest.find(['{', '}']) {
                Some(0) => {
                    out.push(&rest[..1]);
                    rest = &rest[1..];
                }
                Some(i) => {
                    out.push(&rest[..i]);
                    rest = &rest[i..];
                }
                None => {
                    out.push(rest);
                    rest = "";
                }
            }
        }
    }
    out
}

/// A token stream over the HIERARCHY section, which ends at the `MOTION` keyword.
struct Tokens<'a, 'b, I> {
    lines: &'b mut Lines<'a, I>,
    pending: std::collections::VecDeque<(usize, &'a str)>,
}

impl<'a, I: Iterator<Item = (usize, &'a str)>> Tokens<'a, '_, I> {
    fn next(&mut self, what: &str) -> Result<(usize, &'a str), BvhError> {
        while self.pending.is_empty() {
            let (n, line) = self.lines.next_line().ok_or_else(|| self.lines.eof(what))?;
            self.pending.extend(tokens(line).into_iter().map(|t| (n, t)));
        }
        Ok(self.pending.pop_front().expect("pending is non-empty"))
    }

    fn expect(&mut self, word: &str) -> Result<usize, BvhError> {
        let (n, t) = self.next(&format!("`{word}`"))?;
        if t.eq_ignore_ascii_case(word) {
            Ok(n)
        } else {
            Err(self.lines.err(n, format!("expected `{word}`, found `{t}`")))
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, BvhError> {
        let (n, t) = self.next(what)?;
        parse_finite(t).ok_or_else(|| self.lines.err(n, format!("expected {what}, found `{t}`")))
    }

    fn offset(&mut self) -> Result<Vec3, BvhError> {
        self.expect("OFFSET")?;
        Ok(Vec3::new(self.number("offset x")?, self.number("offset y")?, self.number("offset z")?))
    }
}

fn parse_finite(t: &str) -> Option<f64> {
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// At most this many joints and channels per joint: far beyond real rigs, and it bounds the
/// memory a corrupt header can ask for.
const MAX_JOINTS: usize = 10_000;
const MAX_CHANNELS_PER_JOINT: usize = 64;

fn parse_hierarchy<'a, I: Iterator<Item = (usize, &'a str)>>(lines: &mut Lines<'a, I>) -> Result<Skeleton, BvhError> {
    let mut toks = Tokens { lines, pending: Default::default() };
    toks.expect("HIERARCHY")?;
    let (n, root) = toks.next("`ROOT`")?;
    if !root.eq_ignore_ascii_case("ROOT") {
        return Err(toks.lines.err(n, format!("expected `ROOT`, found `{root}`")));
    }
    let mut joints: Vec<Joint> = Vec::new();
    parse_joint(&mut toks, &mut joints, None)?;
    let (n, t) = toks.next("`MOTION`")?;
    if !t.eq_ignore_ascii_case("MOTION") {
        let hint = if t.eq_ignore_ascii_case("ROOT") { " (a file with several ROOTs is not supported)" } else { "" };
        return Err(toks.lines.err(n, format!("expected `MOTION` after the hierarchy, found `{t}`{hint}")));
    }
    if let Some((n, t)) = toks.pending.pop_front() {
        return Err(toks.lines.err(n, format!("unexpected `{t}` after `MOTION`")));
    }
    Ok(Skeleton { joints })
}

/// Parses a joint's name and `{ ... }` block (the `ROOT`/`JOINT` keyword is already consumed).
fn parse_joint<'a, I: Iterator<Item = (usize, &'a str)>>(
    toks: &mut Tokens<'a, '_, I>,
    joints: &mut Vec<Joint>,
    parent: Option<usize>,
) -> Result<(), BvhError> {
    let (n, name) = toks.next("a joint name")?;
    if name == "{" || name == "}" {
        return Err(toks.lines.err(n, "expected a joint name"));
    }
    if joints.len() >= MAX_JOINTS {
        return Err(toks.lines.err(n, format!("more than {MAX_JOINTS} joints")));
    }
    if joints.iter().any(|j| j.name == name) {
        return Err(toks.lines.err(n, format!("joint name `{name}` is used twice")));
    }
    toks.expect("{")?;
    let offset = toks.offset()?;
    let channel_line = toks.expect("CHANNELS")?;
    let (cn, count) = toks.next("the channel count")?;
    let count: usize = count.parse().ok().filter(|c| *c <= MAX_CHANNELS_PER_JOINT).ok_or_else(|| {
        toks.lines.err(cn, format!("expected a channel count (0..={MAX_CHANNELS_PER_JOINT}), found `{count}`"))
    })?;
    let mut channels = Vec::with_capacity(count);
    for _ in 0..count {
        let (n, c) = toks.next("a channel name")?;
        let ch = Channel::parse(c).ok_or_else(|| toks.lines.err(n, format!("unknown channel `{c}`")))?;
        if channels.contains(&ch) {
            return Err(toks.lines.err(n, format!("channel `{c}` appears twice for joint `{name}`")));
        }
        channels.push(ch);
    }
    let joint = Joint { name: name.to_string(), parent, offset, channels, end_sites: Vec::new() };
    let rotations = joint.channels.iter().filter(|c| matches!(c, Channel::Rotation(_))).count();
    if rotations != 0 && rotations != 3 {
        return Err(toks.lines.err(
            channel_line,
            format!(
                "joint `{name}` has {rotations} rotation channels; stylemotion needs 0 or 3 (X, Y and Z in any order)"
            ),
        ));
    }
    let index = joints.len();
    joints.push(joint);
    loop {
        let (n, t) = toks.next("`JOINT`, `End Site` or `}`")?;
        match t.to_ascii_uppercase().as_str() {
            "JOINT" => parse_joint(toks, joints, Some(index))?,
            "END" => {
                toks.expect("Site")?;
                toks.expect("{")?;
                let end = toks.offset()?;
                toks.expect("}")?;
                joints[index].end_sites.push(end);
            }
            "}" => return Ok(()),
            _ => return Err(toks.lines.err(n, format!("expected `JOINT`, `End Site` or `}}`, found `{t}`"))),
        }
    }
}

fn parse_motion<'a, I: Iterator<Item = (usize, &'a str)>>(
    lines: &mut Lines<'a, I>,
    skeleton: Skeleton,
) -> Result<Bvh, BvhError> {
    let header = |lines: &mut Lines<'a, I>, key: &str| -> Result<(usize, &'a str), BvhError> {
        let (n, line) = lines.next_line().ok_or_else(|| lines.eof(&format!("`{key}`")))?;
        let lower = line.to_ascii_lowercase();
        let key_lower = key.to_ascii_lowercase();
        if !lower.starts_with(&key_lower) {
            return Err(lines.err(n, format!("expected `{key} ...`, found `{line}`")));
        }
        Ok((n, line[key.len()..].trim()))
    };
    let (n, frames) = header(lines, "Frames:")?;
    let frames: usize =
        frames.parse().map_err(|_| lines.err(n, format!("expected a frame count, found `{frames}`")))?;
    let (n, ft) = header(lines, "Frame Time:")?;
    let frame_time = parse_finite(ft)
        .filter(|t| *t > 0.0)
        .ok_or_else(|| lines.err(n, format!("expected a positive frame time in seconds, found `{ft}`")))?;
    let per_frame = skeleton.channel_count();
    // Do not trust the header's frame count for the allocation: a corrupt one could ask for terabytes.
    let mut values = Vec::with_capacity(per_frame.saturating_mul(frames.min(100_000)));
    for f in 0..frames {
        let (n, line) = lines
            .next_line()
            .ok_or_else(|| lines.eof(&format!("{frames} frames (the header's count), found only {f}")))?;
        let before = values.len();
        for tok in line.split_whitespace() {
            let v = parse_finite(tok).ok_or_else(|| lines.err(n, format!("expected a number, found `{tok}`")))?;
            values.push(v);
        }
        let found = values.len() - before;
        if found != per_frame {
            return Err(
                lines.err(n, format!("frame {} has {found} values, expected {per_frame} (one per channel)", f + 1))
            );
        }
    }
    if let Some((n, line)) = lines.next_line() {
        let preview: String = line.chars().take(40).collect();
        return Err(lines.err(n, format!("more data after the {frames} frames that the header announces: `{preview}`")));
    }
    Ok(Bvh { skeleton, frame_time, frames, values })
}
