//! The samplers against hand-written references of their formulas, and their determinism.

mod common;

use burn::prelude::*;
use common::{floats, temp_dir, tiny_loaded, toy_k, Toy};
use stylemotion_generate::sampler::{
    ddim_timesteps, guided, guided_separately, invert, karras_timesteps, INVERSION_REFINEMENTS,
};
use stylemotion_generate::{denoise, Conditions, Denoiser, Method, Noise, RootFrom, SamplerSettings, Spacing};
use stylemotion_model::config::DiffusionConfig;
use stylemotion_model::{Diffusion, Heads};

fn paper() -> Diffusion {
    Diffusion::new(&DiffusionConfig::paper())
}

fn toy_cond(b: usize) -> Conditions {
    Conditions::repeat(1, vec![0.0, 1.0, 0.0], b)
}

fn max_diff(a: &[f32], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (*x as f64 - y).abs()).fold(0.0, f64::max)
}

#[test]
fn ddim_with_every_timestep_matches_the_formula() {
    let s = paper();
    let d = Device::flex();
    let x_t = Noise::new(1, 2).next(3, 8, &d);
    let mut reference: Vec<f64> = floats(x_t.clone()).iter().map(|&v| v as f64).collect();
    let settings = SamplerSettings { method: Method::Ddim { steps: 1000 }, ..SamplerSettings::default() };
    let out = denoise(&Toy, &s, x_t, 999, &toy_cond(2), &settings, &mut Noise::new(9, 2), None);
    let ab = s.alpha_bars();
    assert_eq!(ddim_timesteps(999, 1000), (0..1000).rev().collect::<Vec<_>>());
    for t in (0..1000).rev() {
        for v in reference.iter_mut() {
            let eps = toy_k(t) * *v + 0.2;
            let x0 = (*v - (1.0 - ab[t]).sqrt() * eps) / ab[t].sqrt();
            *v = if t == 0 { x0 } else { ab[t - 1].sqrt() * x0 + (1.0 - ab[t - 1]).sqrt() * eps };
        }
    }
    let got = floats(out.x0);
    assert!(max_diff(&got, &reference) < 1e-3, "max diff {}", max_diff(&got, &reference));
}

/// EDM's spacing: from the start to 0, each step the timestep nearest in log σ to the even
/// σ^(1/7) grid, so the steps crowd towards the lowest noise levels; DDPM ignores it.
#[test]
fn karras_spacing_runs_evenly_in_sigma_to_the_seventh_root() {
    let s = paper();
    let ab = s.alpha_bars();
    let sigma = |t: usize| ((1.0 - ab[t]) / ab[t]).sqrt();
    let ts = karras_timesteps(ab, 999, 50, 7.0);
    assert_eq!((ts[0], *ts.last().unwrap()), (999, 0));
    assert!(ts.windows(2).all(|w| w[0] > w[1]), "{ts:?}");
    assert!(ts.len() <= 50 && ts.len() >= 40, "{} steps: {ts:?}", ts.len());
    // Every visited σ is the nearest in log to its grid point among all timesteps.
    let (hi, lo) = (sigma(999).powf(1.0 / 7.0), sigma(0).powf(1.0 / 7.0));
    let grid: Vec<f64> = (0..50).map(|i| (hi + i as f64 / 49.0 * (lo - hi)).powi(7)).collect();
    for g in &grid {
        let nearest =
            (0..1000).min_by(|&a, &b| (sigma(a) / g).ln().abs().total_cmp(&(sigma(b) / g).ln().abs())).unwrap();
        assert!(ts.contains(&nearest), "grid σ {g} → t {nearest} not in {ts:?}");
    }
    // More steps below t = 50 than the uniform spacing's 3 (50, 30 … ): the low noise levels.
    assert!(ts.iter().filter(|&&t| t < 50).count() >= 8, "{ts:?}");
    assert_eq!(ddim_timesteps(999, 50).iter().filter(|&&t| t < 50).count(), 3);
    assert_eq!(karras_timesteps(ab, 999, 1, 7.0), vec![999]);
    let settings = |method| SamplerSettings { method, spacing: Spacing::Karras, ..SamplerSettings::default() };
    assert_eq!(settings(Method::Ddim { steps: 50 }).timesteps(&s, 999), ts);
    assert_eq!(settings(Method::Ddpm).timesteps(&s, 999), (0..1000).rev().collect::<Vec<_>>());
}

#[test]
fn stochastic_ddim_matches_the_formula_with_the_same_noise() {
    let s = paper();
    let d = Device::flex();
    let x_t = Noise::new(1, 2).next(3, 8, &d);
    let mut reference: Vec<f64> = floats(x_t.clone()).iter().map(|&v| v as f64).collect();
    let (steps, eta) = (50, 0.7);
    let settings = SamplerSettings { method: Method::Ddim { steps }, eta: eta as f32, ..SamplerSettings::default() };
    let out = denoise(&Toy, &s, x_t, 999, &toy_cond(2), &settings, &mut Noise::new(9, 2), None);
    let ab = s.alpha_bars();
    let ts = ddim_timesteps(999, steps);
    let mut z = Noise::new(9, 2);
    for (i, &t) in ts.iter().enumerate() {
        let next = ts.get(i + 1).copied();
        // A draw only where the step has noise: every jump but the last.
        let noise = if next.is_some() { floats(z.next(3, 8, &d)) } else { vec![0.0; 48] };
        for (v, n) in reference.iter_mut().zip(noise) {
            let eps = toy_k(t) * *v + 0.2;
            let x0 = (*v - (1.0 - ab[t]).sqrt() * eps) / ab[t].sqrt();
            *v = match next {
                None => x0,
                Some(m) => {
                    let sigma = eta * ((1.0 - ab[m]) / (1.0 - ab[t]) * (1.0 - ab[t] / ab[m])).sqrt();
                    ab[m].sqrt() * x0 + (1.0 - ab[m] - sigma * sigma).sqrt() * eps + sigma * n as f64
                }
            };
        }
    }
    let got = floats(out.x0);
    assert!(max_diff(&got, &reference) < 1e-3, "max diff {}", max_diff(&got, &reference));
    // η = 0 is the deterministic sampler whatever the noise stream.
    let plain = SamplerSettings { method: Method::Ddim { steps }, ..SamplerSettings::default() };
    let x_t = Noise::new(1, 2).next(3, 8, &d);
    let a = floats(denoise(&Toy, &s, x_t.clone(), 999, &toy_cond(2), &plain, &mut Noise::new(9, 2), None).x0);
    let b = floats(denoise(&Toy, &s, x_t, 999, &toy_cond(2), &plain, &mut Noise::new(4, 2), None).x0);
    assert_eq!(a, b);
    assert!(max_diff(&a, &reference) > 1e-2, "η = 0.7 should differ from η = 0");
}

#[test]
fn ddpm_matches_paper_eq_3_with_the_same_noise() {
    let s = paper();
    let d = Device::flex();
    let x_t = Noise::new(1, 2).next(3, 8, &d);
    let mut reference: Vec<f64> = floats(x_t.clone()).iter().map(|&v| v as f64).collect();
    let out = denoise(&Toy, &s, x_t, 999, &toy_cond(2), &SamplerSettings::default(), &mut Noise::new(9, 2), None);
    let (ab, betas) = (s.alpha_bars(), s.betas());
    let mut z = Noise::new(9, 2);
    for t in (0..1000).rev() {
        let noise = if t > 0 { floats(z.next(3, 8, &d)) } else { vec![0.0; 48] };
        for (v, n) in reference.iter_mut().zip(noise) {
            let eps = toy_k(t) * *v + 0.2;
            *v = (*v - betas[t] / (1.0 - ab[t]).sqrt() * eps) / (1.0 - betas[t]).sqrt() + betas[t].sqrt() * n as f64;
        }
    }
    let got = floats(out.x0);
    assert!(max_diff(&got, &reference) < 1e-3, "max diff {}", max_diff(&got, &reference));
}

#[test]
fn guidance_scale_one_is_the_conditional_model_and_zero_the_unconditional() {
    let dir = temp_dir("cfg");
    let loaded = tiny_loaded(&dir);
    let m = &loaded.model;
    let x = Noise::new(4, 2).next(loaded.config.network.n_rot, 32, &loaded.device);
    let cond = Conditions { content: vec![0, 1], style_weights: vec![vec![1.0, 0.0, 0.0], vec![0.0, 0.5, 0.5]] };
    let c = floats(m.predict(x.clone(), 500, &cond).pred);
    let u = floats(m.predict(x.clone(), 500, &cond.unconditional(m.none_content())).pred);
    let close = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    assert_eq!(floats(guided(m, x.clone(), 500, &cond, 1.0, Heads::Predict).pred), c);
    assert!(close(&floats(guided(m, x.clone(), 500, &cond, 0.0, Heads::Predict).pred), &u) < 1e-5);
    let w3: Vec<f32> = c.iter().zip(&u).map(|(c, u)| u + 3.0 * (c - u)).collect();
    assert!(close(&floats(guided(m, x, 500, &cond, 3.0, Heads::Predict).pred), &w3) < 1e-4);
    assert!(close(&c, &u) > 1e-4, "the conditions change the prediction");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn inverting_and_decoding_under_the_same_labels_gives_the_input_back() {
    // DDIB's premise on the toy model (its prediction depends on the content label): DDIM run
    // forwards under the input's own labels and back under the same labels returns the input;
    // inverted under other labels (here "none") and decoded under the input's, it does not.
    let s = paper();
    let d = Device::flex();
    let x0 = Noise::new(3, 1).next(3, 8, &d) * 0.5;
    let own = Conditions::repeat(0, vec![1.0, 0.0, 0.0], 1);
    let none = own.unconditional(Toy.none_content());
    let settings = SamplerSettings { method: Method::Ddim { steps: 200 }, ..SamplerSettings::default() };
    let back = |inverted_under: &Conditions| {
        let x_t = invert(&Toy, &s, x0.clone(), &ddim_timesteps(600, 200), inverted_under, INVERSION_REFINEMENTS);
        floats(denoise(&Toy, &s, x_t, 600, &own, &settings, &mut Noise::new(1, 1), None).x0)
    };
    let input = floats(x0.clone());
    let err = |v: &[f32]| v.iter().zip(&input).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    let (same, other) = (err(&back(&own)), err(&back(&none)));
    assert!(same < 0.01, "same labels: {same}");
    assert!(other > 10.0 * same, "other labels {other} vs same {same}");
    // Under the karras spacing the inversion visits the steps its decode does, and comes back too.
    let karras = SamplerSettings { spacing: Spacing::Karras, ..settings };
    let ts = karras.timesteps(&s, 600);
    assert_ne!(ts, ddim_timesteps(600, 200));
    let x_t = invert(&Toy, &s, x0.clone(), &ts, &own, INVERSION_REFINEMENTS);
    let spaced = err(&floats(denoise(&Toy, &s, x_t, 600, &own, &karras, &mut Noise::new(1, 1), None).x0));
    assert!(spaced < 0.01, "karras spacing: {spaced}");
}

/// The same round trip on the tiny x0 model (untrained: its output layer is random). DDIM's
/// decoder ends with the network's x̂0 at t = 0, so the best a round trip can return is the
/// network's own reconstruction of the input at t = 0. Solved to convergence, the fixed-point
/// inversion comes back to it; the plain step (ε̂ read from x̂0 at t ≈ 0, its error multiplied by
/// up to 100) does not, and every refinement brings the round trip closer. On a random network
/// the iteration converges slowly (about 10 % per refinement), so this test runs up to 40; the
/// shipped count was chosen by transfer scores on the trained model (docs/sampling.md).
#[test]
fn inverting_an_x0_model_returns_its_own_reconstruction_of_the_input() {
    let dir = temp_dir("invert-x0");
    let loaded = tiny_loaded(&dir);
    let (m, s) = (&loaded.model, &loaded.diffusion);
    let x0 = Noise::new(4, 1).next(loaded.config.network.n_rot, 32, &loaded.device) * 0.5;
    let own = Conditions::repeat(0, vec![1.0, 0.0, 0.0], 1);
    let settings = SamplerSettings { method: Method::Ddim { steps: 20 }, ..SamplerSettings::default() };
    let reconstruction = floats(m.predict(x0.clone(), 0, &own).pred);
    let miss = |refinements: usize| {
        let x_t = invert(m, s, x0.clone(), &ddim_timesteps(200, 20), &own, refinements);
        let back = floats(denoise(m, s, x_t, 200, &own, &settings, &mut Noise::new(1, 1), None).x0);
        back.iter().zip(&reconstruction).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max)
    };
    let misses: Vec<f32> = [0, 1, 3, 10, 40].into_iter().map(miss).collect();
    eprintln!("round trip vs the t = 0 reconstruction, refinements 0, 1, 3, 10, 40: {misses:?}");
    assert!(misses.windows(2).all(|w| w[1] < w[0]), "each refinement closer: {misses:?}");
    let (plain, solved) = (misses[0], misses[4]);
    assert!(solved < 0.01, "solved fixed point: {solved}");
    assert!(plain > 20.0 * solved, "plain step {plain} vs solved fixed point {solved}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn separated_guidance_weighs_content_and_style_on_their_own() {
    let dir = temp_dir("separated");
    let loaded = tiny_loaded(&dir);
    let m = &loaded.model;
    let x = Noise::new(5, 2).next(loaded.config.network.n_rot, 32, &loaded.device);
    let cond = Conditions { content: vec![0, 1], style_weights: vec![vec![1.0, 0.0, 0.0], vec![0.0, 1.0, 0.0]] };
    let pred = |c: &Conditions| floats(m.predict(x.clone(), 400, c).pred);
    let (full, content_only, none) =
        (pred(&cond), pred(&cond.without_style()), pred(&cond.unconditional(m.none_content())));
    let close = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    let separated = |wc: f32, ws: f32| floats(guided_separately(m, x.clone(), 400, &cond, wc, ws, Heads::Predict).pred);
    // Weights (1, 1): the plain conditional model; (1, 0): the content alone; (0, 0): nothing.
    assert!(close(&separated(1.0, 1.0), &full) < 1e-5);
    assert!(close(&separated(1.0, 0.0), &content_only) < 1e-5);
    assert!(close(&separated(0.0, 0.0), &none) < 1e-5);
    // Equal weights are plain guidance with that weight.
    assert!(close(&separated(2.5, 2.5), &floats(guided(m, x.clone(), 400, &cond, 2.5, Heads::Predict).pred)) < 1e-4);
    // Each weight by hand.
    let by_hand: Vec<f32> = (0..full.len())
        .map(|i| none[i] + 1.5 * (content_only[i] - none[i]) + 4.0 * (full[i] - content_only[i]))
        .collect();
    assert!(close(&separated(1.5, 4.0), &by_hand) < 1e-4);
    assert!(close(&full, &content_only) > 1e-4, "the style changes the prediction");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn same_seed_same_samples_other_seed_other_samples() {
    let dir = temp_dir("seed");
    let loaded = tiny_loaded(&dir);
    let run = |method: Method, seed: u64| {
        let cond = Conditions::repeat(0, vec![0.0, 1.0, 0.0], 2);
        let settings = SamplerSettings {
            method,
            guidance: 2.0,
            style_guidance: None,
            clamp_x0: None,
            eta: 0.0,
            root_from: RootFrom::default(),
            spacing: Spacing::Uniform,
        };
        let x = Noise::new(seed, 2).next(loaded.config.network.n_rot, 32, &loaded.device);
        let out =
            denoise(&loaded.model, &loaded.diffusion, x, 999, &cond, &settings, &mut Noise::new(seed + 1, 2), None);
        (floats(out.x0), floats(out.root.unwrap()), floats(out.contacts.unwrap()))
    };
    for method in [Method::Ddpm, Method::Ddim { steps: 10 }] {
        let a = run(method, 5);
        assert_eq!(a, run(method, 5), "{method:?}");
        assert_ne!(a.0, run(method, 6).0, "{method:?}");
        assert!(a.0.iter().all(|v| v.is_finite()));
        assert!(a.2.iter().all(|p| (0.0..=1.0).contains(p)));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
