//! Data parallelism inside one training step: the batch cut into shards that run their forward
//! and backward passes on their own threads, their gradients summed before one optimiser step.
//!
//! flex parallelises inside each operation, but most of a step's operations are too small to
//! keep two cores busy (one core did two thirds of the work in a profile of the `cpu` preset at
//! batch 64; docs/performance.md). Two half batches, each a whole forward and backward on its
//! own core, do. Every term of the loss is a (weighted) mean over the batch's samples, so each
//! shard's share is its samples' weighted sum over the whole batch's denominator, and the
//! shards' shares and gradients add up to the whole batch's, up to float rounding.
//!
//! Each shard runs on its own copy of the model whose parameters are fresh autodiff leaves with
//! the same parameter ids: burn merges autodiff graphs that share a node, and one graph's
//! backward holds a lock, so shards that shared the parameters' nodes would take turns.

use std::ops::Range;
use std::sync::{Arc, Mutex};

use burn::module::{ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::optim::GradientsParams;
use burn::prelude::*;

use crate::discriminator::Discriminator;
use crate::step::{predict, Batch, Prediction, Reduction, StepLosses, Term, Trainer};
use crate::unet::{Model, ModelOutput};

/// `shards` contiguous, near-equal ranges of `0..batch` (the first ones one longer), none empty.
pub fn shard_ranges(batch: usize, shards: usize) -> Vec<Range<usize>> {
    let shards = shards.clamp(1, batch.max(1));
    let (base, extra) = (batch / shards, batch % shards);
    let mut start = 0;
    (0..shards)
        .map(|i| {
            let len = base + usize::from(i < extra);
            let range = start..start + len;
            start += len;
            range
        })
        .collect()
}

impl Batch {
    /// The windows `range` of this batch, with their labels, steps and noise.
    pub fn narrow(&self, range: Range<usize>) -> Batch {
        let (start, len) = (range.start, range.len());
        Batch {
            x0: self.x0.clone().narrow(0, start, len),
            root: self.root.clone().narrow(0, start, len),
            contacts: self.contacts.clone().narrow(0, start, len),
            content: self.content[range.clone()].to_vec(),
            style: self.style[range.clone()].to_vec(),
            t: self.t[range].to_vec(),
            eps: self.eps.clone().narrow(0, start, len),
        }
    }
}

impl Trainer {
    /// [`Trainer::step`] with the batch cut at `ranges` (already dropped-out labels). On each
    /// shard's own thread: the generator's forward pass and the shard's share of D's loss and
    /// gradients; then D's Adam step on their sum; then on each shard's thread again its share
    /// of the generator's terms (L_adv scored by the updated D) and their backward pass; the
    /// summed gradients applied once, then the EMA.
    pub(crate) fn sharded_step(&mut self, batch: &Batch, content: &[usize], style: &[usize]) -> StepLosses {
        let ranges = shard_ranges(batch.content.len(), self.shards);
        struct Shard {
            batch: Batch,
            content: Vec<usize>,
            style: Vec<usize>,
            model: Model,
            disc: Option<Discriminator>,
        }
        let shards: Vec<Shard> = ranges
            .into_iter()
            .map(|r| Shard {
                batch: batch.narrow(r.clone()),
                content: content[r.clone()].to_vec(),
                style: style[r].to_vec(),
                model: fork(&self.model),
                disc: self.disc.as_ref().map(fork),
            })
            .collect();
        let windows = batch.content.len();
        let context = self.context();
        let first: Vec<(Prediction, Option<(GradientsParams, f32)>)> = on_own_threads(shards.iter().collect(), |s| {
            let prediction = predict(&context, &s.model, &s.batch, &s.content, &s.style);
            let disc = s.disc.as_ref().map(|disc| {
                let real = Tensor::cat(vec![s.batch.x0.clone(), s.batch.root.clone(), s.batch.contacts.clone()], 1);
                let loss = discriminator_loss_share(
                    disc.forward(real),
                    disc.forward(prediction.fake.clone().detach()),
                    windows,
                );
                let value = loss.clone().into_scalar::<f32>();
                (GradientsParams::from_grads(loss.backward(), disc), value)
            });
            (prediction, disc)
        });
        let (predictions, disc_shares): (Vec<_>, Vec<_>) = first.into_iter().unzip();
        let mut disc_loss = 0.0;
        if let (Some(disc), Some(opt)) = (self.disc.take(), self.opt_disc.as_mut()) {
            let (grads, values): (Vec<_>, Vec<_>) = disc_shares.into_iter().flatten().unzip();
            disc_loss = values.iter().sum();
            let grads = sum_gradients(&disc, grads);
            self.disc = Some(opt.step(self.config.training.train.disc_lr, disc, grads));
        }

        let context = self.context();
        let reduction = Reduction::Share(context.denominators(&batch.t));
        let frozen = self.disc.as_ref().map(|d| d.clone().no_grad());
        let results: Vec<(GradientsParams, Vec<(Term, f32)>)> =
            on_own_threads(shards.iter().zip(predictions).collect(), |(shard, prediction)| {
                let frozen = frozen.clone();
                let logged = context.generator_terms(prediction, &shard.batch, frozen.as_ref(), reduction);
                let total = logged.last().expect("the total is logged last").1.clone();
                let grads = GradientsParams::from_grads(total.backward(), &shard.model);
                let values = Tensor::cat(logged.iter().map(|(_, t)| t.clone().detach()).collect(), 0);
                let values = values.into_data().try_into_vec::<f32>().expect("f32 losses");
                (grads, logged.iter().map(|(term, _)| *term).zip(values).collect())
            });

        let (grads, shares): (Vec<_>, Vec<_>) = results.into_iter().unzip();
        let grads = sum_gradients(&self.model, grads);
        self.apply(grads);
        let mut terms: Vec<(Term, f32)> = Vec::new();
        for shard in shares {
            for (term, value) in shard {
                match terms.iter_mut().find(|(t, _)| *t == term) {
                    Some((_, sum)) => *sum += value,
                    None => terms.push((term, value)),
                }
            }
        }
        let mut losses = StepLosses::from_terms(terms);
        losses.disc = disc_loss;
        losses
    }
}

/// One shard's share of the LSGAN discriminator loss of a batch of `windows` windows: its
/// squared errors summed over the whole batch's element counts, so that the shards' shares add
/// up to `discriminator_loss` of the batch.
fn discriminator_loss_share(real_score: Tensor<3>, fake_score: Tensor<3>, windows: usize) -> Tensor<1> {
    let per_window = |score: &Tensor<3>| (score.dims()[1] * score.dims()[2] * windows) as f32;
    let (real_count, fake_count) = (per_window(&real_score), per_window(&fake_score));
    (real_score - 1.0).square().sum() / real_count + fake_score.square().sum() / fake_count
}

/// `f` on each item, each on a thread of its own whose flex operations run single-threaded (a
/// one-thread rayon pool per shard, made once), when the current rayon pool has a thread for
/// every item; otherwise one after the other here. Shards on separate cores then never wait for
/// each other inside an operation, as two processes would not (docs/performance.md: shards that
/// shared one pool ran no faster than the whole batch).
fn on_own_threads<I: Send, T: Send>(items: Vec<I>, f: impl Fn(I) -> T + Sync) -> Vec<T> {
    if items.len() < 2 || rayon::current_num_threads() < items.len() {
        return items.into_iter().map(f).collect();
    }
    let pools = single_thread_pools(items.len());
    std::thread::scope(|scope| {
        let f = &f;
        let running: Vec<_> =
            items.into_iter().zip(pools).map(|(item, pool)| scope.spawn(move || pool.install(|| f(item)))).collect();
        running.into_iter().map(|h| h.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))).collect()
    })
}

/// `n` one-thread rayon pools, kept for the life of the process.
fn single_thread_pools(n: usize) -> Vec<Arc<rayon::ThreadPool>> {
    static POOLS: Mutex<Vec<Arc<rayon::ThreadPool>>> = Mutex::new(Vec::new());
    let mut pools = POOLS.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    while pools.len() < n {
        let shard = pools.len();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .thread_name(move |_| format!("stylemotion-shard-{shard}"))
            .build()
            .expect("a thread for a training shard");
        pools.push(Arc::new(pool));
    }
    pools[..n].to_vec()
}

/// The fewest samples worth a thread of their own in a forward pass without gradients.
pub const MIN_INFERENCE_SHARD: usize = 8;

/// `forward` over `0..batch` cut into one shard per thread of the current rayon pool (each at
/// least [`MIN_INFERENCE_SHARD`] samples), the shards run in parallel and their outputs joined in
/// order. For forward passes without autodiff: every layer of the network treats its samples
/// independently, so the output is the whole batch's.
pub fn forward_in_shards(batch: usize, forward: impl Fn(Range<usize>) -> ModelOutput + Sync) -> ModelOutput {
    let shards = rayon::current_num_threads().min(batch / MIN_INFERENCE_SHARD).max(1);
    if shards == 1 {
        return forward(0..batch);
    }
    let outputs = on_own_threads(shard_ranges(batch, shards), &forward);
    let join = |part: fn(&ModelOutput) -> Option<Tensor<3>>| -> Option<Tensor<3>> {
        outputs.iter().map(part).collect::<Option<Vec<_>>>().map(|parts| Tensor::cat(parts, 0))
    };
    ModelOutput {
        pred: join(|o| Some(o.pred.clone())).expect("every shard predicts"),
        root: join(|o| o.root.clone()),
        contacts: join(|o| o.contacts.clone()),
    }
}

/// A copy of `module` whose parameters are new autodiff leaves (same values, same ids), so that
/// what is computed from it forms an autodiff graph of its own.
pub fn fork<M: Module>(module: &M) -> M {
    struct Fresh;
    impl ModuleMapper for Fresh {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let tracked = param.val().is_require_grad();
            param.map(|t| {
                let t = t.detach();
                if tracked {
                    t.require_grad()
                } else {
                    t
                }
            })
        }
    }
    module.clone().map(&mut Fresh)
}

/// The sum of the shards' gradients, parameter by parameter, in shard order.
pub fn sum_gradients<M: Module>(module: &M, shards: Vec<GradientsParams>) -> GradientsParams {
    struct Sum {
        shards: Vec<GradientsParams>,
        total: GradientsParams,
    }
    impl ModuleVisitor for Sum {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let id: ParamId = param.id;
            let sum = self.shards.iter_mut().filter_map(|g| g.remove::<D>(id)).reduce(|a, b| a + b);
            if let Some(sum) = sum {
                self.total.register(id, sum);
            }
        }
    }
    let mut sum = Sum { shards, total: GradientsParams::new() };
    module.visit(&mut sum);
    sum.total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_cover_the_batch_in_order() {
        assert_eq!(shard_ranges(64, 2), vec![0..32, 32..64]);
        assert_eq!(shard_ranges(7, 3), vec![0..3, 3..5, 5..7]);
        assert_eq!(shard_ranges(3, 8), vec![0..1, 1..2, 2..3]);
        assert_eq!(shard_ranges(5, 0), vec![0..5]);
    }
}
