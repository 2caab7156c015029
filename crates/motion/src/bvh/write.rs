//! BVH writer: the standard layout (tabs, `End Site` blocks, one frame per line) that Blender and
//! three.js's BVHLoader import, with numbers that our reader reads back exactly.

use std::fmt::Write as _;
use std::path::Path;

use super::{Bvh, BvhError};
use crate::geom::Vec3;
use crate::skeleton::Skeleton;

/// Writes a BVH file atomically (a temporary file renamed over the target).
pub fn write_bvh(bvh: &Bvh, path: &Path) -> Result<(), BvhError> {
    let text = to_bvh_string(bvh);
    let tmp = path.with_extension("bvh.tmp");
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| BvhError::new(path, None, format!("cannot write file: {e}")))
}

pub fn to_bvh_string(bvh: &Bvh) -> String {
    let mut out = String::with_capacity(bvh.values.len() * 12 + 4096);
    out.push_str("HIERARCHY\n");
    for root in (0..bvh.skeleton.len()).filter(|&j| bvh.skeleton.joints[j].parent.is_none()) {
        write_joint(&mut out, &bvh.skeleton, root, 0);
    }
    out.push_str("MOTION\n");
    let _ = writeln!(out, "Frames: {}", bvh.frames);
    let _ = writeln!(out, "Frame Time: {}", number(bvh.frame_time));
    // Values go out in the order the hierarchy is written (depth first), whatever the joint order.
    let sk = &bvh.skeleton;
    let mut starts = Vec::with_capacity(sk.len());
    let mut acc = 0;
    for j in &sk.joints {
        starts.push(acc);
        acc += j.channels.len();
    }
    let columns: Vec<usize> =
        depth_first(sk).into_iter().flat_map(|j| starts[j]..starts[j] + sk.joints[j].channels.len()).collect();
    for f in 0..bvh.frames {
        let row = &bvh.values[f * acc..(f + 1) * acc];
        for (i, &c) in columns.iter().enumerate() {
            if i > 0 {
                out.push(' ');
            }
            out.push_str(&number(row[c]));
        }
        out.push('\n');
    }
    out
}

fn depth_first(sk: &Skeleton) -> Vec<usize> {
    fn visit(sk: &Skeleton, j: usize, out: &mut Vec<usize>) {
        out.push(j);
        for c in sk.children(j) {
            visit(sk, c, out);
        }
    }
    let mut out = Vec::with_capacity(sk.len());
    for root in (0..sk.len()).filter(|&j| sk.joints[j].parent.is_none()) {
        visit(sk, root, &mut out);
    }
    out
}

fn write_joint(out: &mut String, skeleton: &Skeleton, j: usize, depth: usize) {
    let joint = &skeleton.joints[j];
    let pad = "\t".repeat(depth);
    let keyword = if joint.parent.is_none() { "ROOT" } else { "JOINT" };
    let _ = writeln!(out, "{pad}{keyword} {}", joint.name);
    let _ = writeln!(out, "{pad}{{");
    let _ = writeln!(out, "{pad}\tOFFSET {}", vec3(joint.offset));
    let names: Vec<String> = joint.channels.iter().map(|c| c.bvh_name()).collect();
    let _ = writeln!(out, "{pad}\tCHANNELS {} {}", names.len(), names.join(" ")).map(|_| ());
    for child in skeleton.children(j) {
        write_joint(out, skeleton, child, depth + 1);
    }
    for end in &joint.end_sites {
        let _ = writeln!(out, "{pad}\tEnd Site");
        let _ = writeln!(out, "{pad}\t{{");
        let _ = writeln!(out, "{pad}\t\tOFFSET {}", vec3(*end));
        let _ = writeln!(out, "{pad}\t}}");
    }
    let _ = writeln!(out, "{pad}}}");
}

fn vec3(v: Vec3) -> String {
    format!("{} {} {}", number(v.0[0]), number(v.0[1]), number(v.0[2]))
}

/// The shortest decimal that parses back to the same f64; exponent form for tiny and huge values
/// (every BVH importer we target reads `1.5e-7`).
fn number(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".to_string()
    } else if (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}
