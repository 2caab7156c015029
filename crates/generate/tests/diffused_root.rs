//! Sampling and restyling with a model whose root is diffused with the rotations
//! (`NetworkConfig::diffuse_root`), on an untrained tiny model.

mod common;

use common::{temp_dir, tiny_loaded, tiny_loaded_with};
use stylemotion_generate::clip::to_clips;
use stylemotion_generate::labels::style_weights;
use stylemotion_generate::{sample, transfer, Input, Method, Noise, Request, RootFrom, SamplerSettings, Stitching};
use stylemotion_generate::{RootPath, TransferMethod, TransferRequest};
use stylemotion_motion::geom::Axis;
use stylemotion_motion::synthetic::{humanoid, wavy_motion};

/// Where x carries the root (the baselines, a diffused root), the clip's root is x's, not the
/// head's: under guidance only x holds the guided root.
#[test]
fn clips_take_the_root_from_x_where_it_is_diffused() {
    let dir = temp_dir("root-from-x");
    let loaded = tiny_loaded(&dir);
    let (n_rot, d) = (loaded.config.network.n_rot, &loaded.device);
    let x = Noise::new(1, 1).next(n_rot + 4, 32, d);
    let head = Noise::new(2, 1).next(4, 32, d);
    let contacts = || Some(Noise::new(3, 1).next(4, 32, d).clamp(0.0, 1.0));
    let from_x = to_clips(&loaded, x.clone(), None, contacts(), RootFrom::Head);
    let with_head = to_clips(&loaded, x.clone(), Some(head.clone()), contacts(), RootFrom::Head);
    assert_eq!(with_head[0].rows, from_x[0].rows);
    let rotations_only = to_clips(&loaded, x.narrow(1, 0, n_rot), Some(head), contacts(), RootFrom::Head);
    assert_ne!(rotations_only[0].rows, from_x[0].rows, "without a diffused root the head's is read");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_model_with_a_diffused_root_samples_long_clips_and_restyles() {
    let dir = temp_dir("diffused-root");
    let loaded = tiny_loaded_with(&dir, |c| c.network.diffuse_root = true);
    assert_eq!(loaded.config.diffused_channels(), loaded.config.network.n_rot + 4);
    let w = loaded.config.network.n_rot + 8;
    let root = |rows: &[f32], f: usize| rows[f * w + w - 8..f * w + w - 4].to_vec();
    let settings = SamplerSettings { method: Method::Ddim { steps: 10 }, ..SamplerSettings::default() };
    for stitching in [Stitching::Joint, Stitching::Sequential] {
        let req = Request {
            content: 0,
            style_weights: style_weights(&loaded.info.styles, "old").unwrap(),
            n: 2,
            frames: 56,
            overlap: 8,
            stitching,
            settings,
            seed: 4,
        };
        let clips = sample(&loaded, &req).unwrap().clips;
        assert_eq!(clips.len(), 2);
        for clip in &clips {
            assert_eq!(clip.frames, 56);
            assert!(clip.rows.iter().all(|v| v.is_finite()), "{stitching:?}");
            assert!((1..56).any(|f| root(&clip.rows, f) != root(&clip.rows, 0)), "{stitching:?}: the root moves");
        }
    }
    let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
    let input = Input::encode(&loaded, &wavy_motion(&sk, 45, 30.0, 9)).unwrap();
    let mut req = TransferRequest {
        content: loaded.config.network.n_contents,
        style_weights: style_weights(&loaded.info.styles, "proud").unwrap(),
        strength: 0.6,
        method: TransferMethod::Sdedit,
        source: None,
        root: RootPath::Free,
        path_guidance: 0.0,
        settings,
        overlap: 8,
        stitching: Stitching::Joint,
        seed: 1,
    };
    let free = transfer(&loaded, &input, &req).unwrap();
    assert_eq!(free.frames, 45);
    assert!((0..45).any(|f| root(&free.rows, f) != root(&input.rows, f)), "the root is the model's");
    req.root = RootPath::Kept;
    let kept = transfer(&loaded, &input, &req).unwrap();
    assert!((0..45).all(|f| root(&kept.rows, f) == root(&input.rows, f)), "the kept root is the input's");
    std::fs::remove_dir_all(&dir).unwrap();
}
