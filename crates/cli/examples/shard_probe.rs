use std::time::Instant;
use burn::prelude::*;
use burn::tensor::Distribution;
use stylemotion_model::{init_params, Model, ModelConfig};

fn run(model: &Model, b: usize, device: &Device, backward: bool) {
    let x = Tensor::<3>::random([b, 126, 32], Distribution::Normal(0.0, 1.0), device);
    let ints = |v: i64| Tensor::<1, Int>::from_ints(vec![v; b].as_slice(), device);
    let out = model.forward(x, ints(5), ints(1), ints(2));
    let loss = out.pred.square().mean();
    if backward {
        let g = loss.backward();
        let _ = g;
    } else {
        let _ = loss.into_scalar::<f32>();
    }
}

fn main() {
    let config = ModelConfig::preset("cpu", 126, 18, 19).unwrap();
    for backward in [false, true] {
        let device = if backward { Device::flex().autodiff() } else { Device::flex() };
        let model = Model::new(&config, &device);
        init_params(&model);
        let pool1 = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let pool2 = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        for _ in 0..3 {
            let t = Instant::now();
            pool1.install(|| run(&model, 64, &device, backward));
            let whole = t.elapsed().as_secs_f64() * 1e3;
            let t = Instant::now();
            pool1.install(|| run(&model, 32, &device, backward));
            let half = t.elapsed().as_secs_f64() * 1e3;
            let m2 = stylemotion_model::shards::fork(&model);
            let m1 = stylemotion_model::shards::fork(&model);
            let t = Instant::now();
            std::thread::scope(|s| {
                let a = s.spawn(|| pool1.install(|| run(&m1, 32, &device, backward)));
                let b = s.spawn(|| pool2.install(|| run(&m2, 32, &device, backward)));
                a.join().unwrap();
                b.join().unwrap();
            });
            let two = t.elapsed().as_secs_f64() * 1e3;
            println!("backward {backward}: b64 one thread {whole:.0} ms, b32 one thread {half:.0}, two b32 on two threads {two:.0}");
        }
    }
}
