//! `stylemotion transfer`: restyle a BVH clip with a trained model (SDEdit or DDIM inversion),
//! keeping its root path; prints how far the result's path is from the input's.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use stylemotion_data::representation::FrameLayout;
use stylemotion_eval::kept::kept_between;
use stylemotion_generate::labels::{content_index, style_weights};
use stylemotion_generate::transfer::root_path_distance;
use stylemotion_generate::windows::{default_overlap, Plan};
use stylemotion_generate::{transfer, Input, Loaded, SamplerSettings, TransferMethod, TransferRequest, UserRig};
use stylemotion_motion::{read_bvh, Motion};

use crate::commands::clip_out::{file_safe, write_clip, write_transfer_preview, ClipFlags, DEFAULT_DDIM_STEPS};
use crate::commands::model_source::{load_classifiers, ModelArgs};

#[derive(Args)]
pub struct TransferArgs {
    /// The clip to restyle: on the model's skeleton, or on another rig (the CMU skeleton, Mixamo,
    /// a rig whose joint names say what they are), which is retargeted onto the model's and the
    /// result back onto the input's rig.
    input: PathBuf,
    /// A TOML file naming the input rig's joints (`left_forearm = "elbow_L"`), for a rig whose
    /// names the guess gets wrong (docs/retargeting.md).
    #[arg(long)]
    rig_map: Option<PathBuf>,
    #[command(flatten)]
    model: ModelArgs,
    /// Target style, or a blend such as `angry=0.5,old=0.5`.
    #[arg(long)]
    style: String,
    /// How much to change, 0..1: the input is noised to t0 = strength·T.
    #[arg(long, default_value_t = 0.5, value_parser = crate::choices::unit_interval)]
    strength: f64,
    /// sdedit or inversion (DDIB: DDIM inversion under the input's own labels, then DDIM back
    /// under the target's).
    #[arg(long, value_enum, default_value_t = crate::choices::Transfer::Sdedit)]
    method: crate::choices::Transfer,
    /// Content label to condition on, or `none` to let the input alone carry its content
    /// (default: the input's own content, from --source-content or the built-in classifier:
    /// chosen by the transfer curve of docs/sampling.md).
    #[arg(long)]
    content: Option<String>,
    /// The input's own content label: the default --content, and what inversion runs under
    /// (default: estimated by the built-in content classifier).
    #[arg(long)]
    source_content: Option<String>,
    /// The input's own style, which inversion runs under (default: estimated by the built-in
    /// style classifier).
    #[arg(long)]
    source_style: Option<String>,
    /// The reverse process for SDEdit (inversion always uses DDIM); DDIM's steps span the whole
    /// schedule up to t0.
    #[command(flatten)]
    sampler: crate::choices::SamplerArgs,
    /// Frames each later window shares with the previous one, for inputs longer than a window
    /// (default: a quarter window).
    #[arg(long)]
    overlap: Option<usize>,
    /// How SDEdit stitches the windows of a long input: `joint` (all denoised together, their
    /// predictions averaged over the overlaps at every step) or `sequential` (each inpaints the
    /// one before). Inversion always runs its windows one after the other.
    #[arg(long, value_enum, default_value = "joint")]
    stitch: crate::choices::StitchArg,
    /// Let the model choose the root's speed and path for the new style (its root head) instead
    /// of keeping the input's.
    #[arg(long, conflicts_with = "retime_root")]
    free_root: bool,
    /// Weight of the guidance that generates the rotations for the kept root path (the root
    /// head's disagreement with it, docs/sampling.md); 0 turns it off.
    #[arg(long, default_value_t = 0.0)]
    path_guidance: f32,
    /// Keep the input's route (the curve on the floor and the facing along it) but walk it at the
    /// pace the model predicts for the new style: an elderly walk covers less of it.
    #[arg(long)]
    retime_root: bool,
    /// Output folder.
    #[arg(long, default_value = "transfer")]
    out: PathBuf,
    #[command(flatten)]
    flags: ClipFlags,
}

pub fn run(args: &TransferArgs) -> Result<()> {
    let method = TransferMethod::from(args.method);
    let sampler = args.sampler.method(DEFAULT_DDIM_STEPS)?;
    let loaded = args.model.load()?;
    let style_weights = style_weights(&loaded.info.styles, &args.style)?;
    let bvh = read_bvh(&args.input)?;
    if bvh.frames < 2 {
        anyhow::bail!("{}: a clip needs at least 2 frames", args.input.display());
    }
    let given = Motion::from_bvh(&bvh);
    // A clip on another rig is restyled on the model's skeleton and written back onto its own.
    let bridge = if given.skeleton.same_topology(&loaded.rig.skeleton) {
        None
    } else {
        let bridge = UserRig::new(&loaded, &given, args.rig_map.as_deref())
            .with_context(|| format!("{}", args.input.display()))?;
        println!("{}", bridge.report());
        Some(bridge)
    };
    let on_model = match &bridge {
        Some(b) => b.to_model(&given)?,
        None => given.clone(),
    };
    let input = Input::encode(&loaded, &on_model).with_context(|| format!("{}", args.input.display()))?;
    // The input's own labels: what inversion runs under, and the content the restyling is
    // conditioned on unless --content says otherwise.
    let own = (method == TransferMethod::Inversion || args.content.is_none())
        .then(|| source_labels(args, &loaded, &input, bridge.is_some()))
        .transpose()?;
    let content = match args.content.as_deref() {
        Some("none") => loaded.config.network.n_contents,
        Some(c) => content_index(&loaded.info.contents, c)?,
        None => own.as_ref().expect("the input's labels").0,
    };
    let source = own.filter(|_| method == TransferMethod::Inversion);
    let req = TransferRequest {
        content,
        style_weights,
        strength: args.strength,
        method,
        source,
        root: crate::choices::root_path(args.free_root, args.retime_root),
        path_guidance: args.path_guidance,
        settings: SamplerSettings {
            method: sampler,
            guidance: args.flags.guidance,
            // Transfer guides style on its own by default (docs/sampling.md, the transfer curve).
            style_guidance: Some(
                args.flags.style_guidance.unwrap_or(stylemotion_eval::settings::TRANSFER_STYLE_GUIDANCE),
            ),
            clamp_x0: None,
            eta: args.sampler.eta as f32,
            root_from: args.sampler.root_from.into(),
            spacing: args.sampler.spacing.into(),
        },
        overlap: args.overlap.unwrap_or(default_overlap(loaded.config.network.window)),
        stitching: args.stitch.into(),
        seed: args.flags.seed,
    };
    let clock = std::time::Instant::now();
    let clip = transfer(&loaded, &input, &req)?;
    println!(
        "restyled {} frames with {} at strength {} ({}) in {:.1} s",
        input.frames,
        method.name(),
        args.strength,
        crate::commands::clip_out::describe_sampling(&req.settings),
        clock.elapsed().as_secs_f64()
    );
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let stem_in = args.input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "clip".into());
    let stem = args.out.join(format!("{stem_in}_to_{}", file_safe(&args.style)));
    let given_ref = &given;
    let onto = bridge.as_ref().map(|b| move |m: &Motion| Ok(b.from_model(m, given_ref)?));
    let onto_rig = onto.as_ref().map(|f| f as &dyn Fn(&Motion) -> Result<Motion>);
    let written = write_clip(&loaded, &clip, &stem, args.flags.post_process(), false, onto_rig)?;
    if !args.flags.no_preview {
        write_transfer_preview(&given, &written.in_file, &stem, &args.style)?;
    }
    let motion = written.on_model;
    let d = root_path_distance(&motion, &input.motion, loaded.rig.keys.pelvis) / loaded.rig.units_per_metre;
    println!("root path distance to the input: {:.1} mm (mean over frames, ground plane)", 1000.0 * d);
    let plan = Plan::new(input.frames, loaded.config.network.window, req.overlap)?;
    let borders = plan.borders();
    if !borders.is_empty() {
        crate::commands::sample::report_borders(&loaded, &clip, &borders);
    }
    let kept = kept_between(&input.motion, &motion, &loaded.rig, loaded.info.prepare.encode.contacts);
    let gait = match (kept.gait_correlation, kept.gait_lag_frames) {
        (Some(r), Some(lag)) => {
            format!("gait correlation {r:.2} (best lag {lag} frame{})", if lag == 1 { "" } else { "s" })
        }
        _ => "no alternating gait in both clips".into(),
    };
    println!(
        "kept of the input: foot contacts agree in {:.0} % of frames, {gait}, root-aligned joint distance {:.1} cm \
         (legs {:.1}, arms {:.1}, torso {:.1})",
        100.0 * kept.contact_agreement,
        100.0 * kept.joint_distance_m,
        100.0 * kept.part_distance_m[0],
        100.0 * kept.part_distance_m[1],
        100.0 * kept.part_distance_m[2]
    );
    Ok(())
}

/// The input's own (content, style weights): from `--source-content` / `--source-style`, else the
/// built-in classifiers' reading of the whole input (said which, and said to be doubtful for a
/// clip `retargeted` from another rig). A label the model does not
/// know, or an input the classifiers cannot read (another representation), gives "none".
fn source_labels(args: &TransferArgs, loaded: &Loaded, input: &Input, retargeted: bool) -> Result<(usize, Vec<f32>)> {
    let info = &loaded.info;
    let none_content = loaded.config.network.n_contents;
    let mut none_style = vec![0.0; loaded.config.network.n_styles + 1];
    none_style[loaded.config.network.n_styles] = 1.0;
    let mut estimated: Option<(String, String)> = None;
    let mut unreadable = false;
    if args.source_content.is_none() || args.source_style.is_none() {
        let classifiers = load_classifiers(None, &burn::prelude::Device::flex())?;
        let m = &classifiers.meta;
        if m.frame_layout == (FrameLayout { rotations: loaded.config.network.n_rot }) {
            let out = classifiers.classify(&[input.rows.as_slice()]);
            estimated = Some((m.contents[out.content[0]].clone(), m.styles[out.style[0]].clone()));
        } else {
            unreadable = true;
        }
    }
    let from_classifier = if unreadable {
        "the built-in classifiers read another skeleton; --source-content and --source-style give the labels"
    } else {
        "estimated by the built-in classifiers"
    };
    let content = match (&args.source_content, &estimated) {
        (Some(c), _) => (content_index(&info.contents, c)?, format!("{c} (--source-content)")),
        (None, Some((c, _))) => match content_index(&info.contents, c) {
            Ok(i) => (i, format!("{c} ({from_classifier})")),
            Err(_) => (none_content, format!("none ({c}, estimated, is not the model's)")),
        },
        (None, None) => (none_content, format!("none ({from_classifier})")),
    };
    let style = match (&args.source_style, &estimated) {
        (Some(s), _) => (style_weights(&info.styles, s)?, format!("{s} (--source-style)")),
        (None, Some((_, s))) => match style_weights(&info.styles, s) {
            Ok(w) => (w, format!("{s} ({from_classifier})")),
            Err(_) => (none_style.clone(), format!("none ({s}, estimated, is not the model's)")),
        },
        (None, None) => (none_style.clone(), format!("none ({from_classifier})")),
    };
    println!("the input's labels: content {}, style {}", content.1, style.1);
    if retargeted && estimated.is_some() && args.source_content.is_none() {
        // docs/retargeting.md: the classifiers read clips of other datasets poorly.
        println!(
            "  (read on the clip retargeted from another rig: the classifiers know only the training actors; \
             if the content is wrong, give it with --source-content)"
        );
    }
    Ok((content.0, style.0))
}
