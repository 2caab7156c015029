//! Inpainting, long clips, style transfer and the model-file loader on an untrained tiny model.

mod common;

use burn::prelude::*;
use common::{floats, temp_dir, tiny_loaded};
use stylemotion_generate::jump::border_jump;
use stylemotion_generate::labels::style_weights;
use stylemotion_generate::sampler::Known;
use stylemotion_generate::{
    denoise, sample, transfer, Conditions, Input, Method, Noise, Request, SamplerSettings, Stitching,
};
use stylemotion_generate::{RootFrom, RootPath, TransferMethod, TransferRequest};
use stylemotion_motion::geom::Axis;
use stylemotion_motion::kinematics::world_positions;
use stylemotion_motion::synthetic::{humanoid, wavy_motion};

#[test]
fn inpainting_keeps_the_known_frames() {
    let dir = temp_dir("inpaint");
    let loaded = tiny_loaded(&dir);
    let (c, d) = (loaded.config.network.n_rot, &loaded.device);
    let values = Noise::new(1, 1).next(c, 32, d) * 0.5;
    let mask = Tensor::cat(vec![Tensor::<3>::ones([1, 1, 8], d), Tensor::zeros([1, 1, 24], d)], 2);
    let known = Known { values: values.clone(), mask, exact: true };
    let cond = Conditions::repeat(0, vec![1.0, 0.0, 0.0], 1);
    let settings = SamplerSettings { method: Method::Ddim { steps: 20 }, ..SamplerSettings::default() };
    let x = Noise::new(2, 1).next(c, 32, d);
    let out = denoise(&loaded.model, &loaded.diffusion, x, 999, &cond, &settings, &mut Noise::new(3, 1), Some(&known));
    let (got, want) = (floats(out.x0), floats(values));
    for ch in 0..c {
        for f in 0..8 {
            assert!((got[ch * 32 + f] - want[ch * 32 + f]).abs() < 1e-6);
        }
    }
    assert!((0..c).any(|ch| (got[ch * 32 + 20] - want[ch * 32 + 20]).abs() > 1e-3), "free frames are generated");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn joint_stitching_of_one_window_is_the_plain_sampler() {
    let dir = temp_dir("joint-one");
    let loaded = tiny_loaded(&dir);
    for method in [Method::Ddim { steps: 10 }, Method::Ddpm] {
        let req = |stitching| Request {
            content: 0,
            style_weights: style_weights(&loaded.info.styles, "old").unwrap(),
            n: 2,
            frames: 32,
            overlap: 8,
            stitching,
            settings: SamplerSettings {
                method,
                guidance: 1.5,
                style_guidance: None,
                clamp_x0: None,
                eta: 0.0,
                root_from: RootFrom::default(),
                ..SamplerSettings::default()
            },
            seed: 3,
        };
        let joint = sample(&loaded, &req(Stitching::Joint)).unwrap();
        let sequential = sample(&loaded, &req(Stitching::Sequential)).unwrap();
        for (a, b) in joint.clips.iter().zip(&sequential.clips) {
            let largest = a.rows.iter().zip(&b.rows).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
            assert!(largest < 1e-3, "{method}: joint and sequential differ by {largest}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn long_clips_are_stitched_and_their_borders_measured() {
    let dir = temp_dir("long");
    let loaded = tiny_loaded(&dir);
    let req = |stitching| Request {
        content: 0,
        style_weights: style_weights(&loaded.info.styles, "old=0.5,proud=0.5").unwrap(),
        n: 2,
        frames: 90,
        overlap: 8,
        stitching,
        settings: SamplerSettings {
            method: Method::Ddim { steps: 10 },
            guidance: 1.5,
            style_guidance: None,
            clamp_x0: None,
            eta: 0.0,
            root_from: RootFrom::default(),
            ..SamplerSettings::default()
        },
        seed: 7,
    };
    let mut made = Vec::new();
    for stitching in [Stitching::Sequential, Stitching::Joint] {
        let out = sample(&loaded, &req(stitching)).unwrap();
        // Windows at 0, 24, 48 and (pulled back) 58: each cross-fade's first frame and the frame
        // after it.
        assert_eq!(out.borders, vec![24, 32, 48, 56, 58, 80]);
        assert_eq!(stylemotion_generate::windows::Plan::new(90, 32, 8).unwrap().borders(), out.borders);
        assert_eq!(out.clips.len(), 2);
        let again = sample(&loaded, &req(stitching)).unwrap();
        assert_eq!(out.clips, again.clips, "{stitching:?}: the same seed gives the same clips");
        let motion = out.clips[0].decode(&loaded);
        assert_eq!(motion.frames(), 90);
        let jump = border_jump(&world_positions(&motion), motion.skeleton.len(), &out.borders).unwrap();
        assert!(jump.ratio.is_finite() && jump.median > 0.0, "{stitching:?}: {jump:?}");
        made.push(out.clips);
    }
    assert_ne!(made[0], made[1], "the two stitchings are different samplers");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn transfer_strength_zero_returns_the_input_and_the_root_is_kept() {
    let dir = temp_dir("transfer");
    let loaded = tiny_loaded(&dir);
    let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
    let input = Input::encode(&loaded, &wavy_motion(&sk, 45, 30.0, 9)).unwrap();
    let mut req = TransferRequest {
        content: loaded.config.network.n_contents,
        style_weights: style_weights(&loaded.info.styles, "old").unwrap(),
        strength: 0.0,
        method: TransferMethod::Sdedit,
        source: None,
        root: RootPath::Kept,
        path_guidance: 0.0,
        settings: SamplerSettings { method: Method::Ddim { steps: 10 }, ..SamplerSettings::default() },
        overlap: 8,
        stitching: Stitching::Joint,
        seed: 1,
    };
    let same = transfer(&loaded, &input, &req).unwrap();
    assert_eq!(same.rows, input.rows);
    let w = loaded.config.network.n_rot + 8;
    for method in [TransferMethod::Sdedit, TransferMethod::Inversion] {
        req.strength = 0.6;
        req.method = method;
        let out = transfer(&loaded, &input, &req).unwrap();
        assert_eq!(out.frames, 45);
        assert_ne!(out.rows, input.rows);
        for f in 0..45 {
            let r = f * w + loaded.config.network.n_rot;
            assert_eq!(out.rows[r..r + 4], input.rows[r..r + 4], "{method:?}: root of frame {f}");
        }
    }
    // With a free root the model's own root head decides the path.
    req.root = RootPath::Free;
    let free = transfer(&loaded, &input, &req).unwrap();
    let root = |rows: &[f32], f: usize| {
        rows[f * w + loaded.config.network.n_rot..f * w + loaded.config.network.n_rot + 4].to_vec()
    };
    assert!((0..45).any(|f| root(&free.rows, f) != root(&input.rows, f)), "the root is the model's");
    assert_eq!(free.start, input.start);
    req.root = RootPath::Kept;
    // Retimed, the root follows the input's route at the model's pace: other root channels, the
    // same frame count (the route itself is checked in `retime`'s tests).
    req.root = RootPath::Retimed;
    let retimed = transfer(&loaded, &input, &req).unwrap();
    assert_eq!(retimed.frames, 45);
    assert!((0..45).any(|f| root(&retimed.rows, f) != root(&input.rows, f)), "the pace is the model's");
    req.root = RootPath::Kept;
    req.strength = 1.5;
    let e = transfer(&loaded, &input, &req).unwrap_err().to_string();
    assert!(e.contains("between 0 and 1"), "{e}");
    let mut other = humanoid([Axis::Z, Axis::X, Axis::Y]);
    other.joints[3].name = "Elsewhere".into();
    let e = Input::encode(&loaded, &wavy_motion(&other, 40, 30.0, 1)).unwrap_err().to_string();
    assert!(e.contains("not the model's") && e.contains("Elsewhere"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn path_guidance_steps_down_the_root_heads_disagreement_with_the_kept_path() {
    let dir = temp_dir("path-guide");
    let loaded = tiny_loaded(&dir);
    let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
    let input = Input::encode(&loaded, &wavy_motion(&sk, 40, 30.0, 4)).unwrap();
    let cond = Conditions::repeat(0, style_weights(&loaded.info.styles, "old").unwrap(), 1);
    let guide = stylemotion_generate::path_guide::PathGuide::new(&loaded, &input, 32, &cond, 1.0).unwrap();
    let x = Noise::new(3, 1).next(loaded.config.network.n_rot, 32, &loaded.device);
    let step = guide.correction(4, &x, 300);
    assert_eq!(step.dims(), x.dims());
    let before = guide.disagreement(4, &x, 300);
    // A small move of x_t along the correction (minus the gradient) lowers the disagreement, and
    // the same move the other way raises it.
    let along = guide.disagreement(4, &(x.clone() + step.clone() * 0.01), 300);
    let against = guide.disagreement(4, &(x - step * 0.01), 300);
    assert!(along < before && before < against, "{along} < {before} < {against}");
    std::fs::remove_dir_all(&dir).unwrap();
}
