#!/usr/bin/python3
"""PyTorch reference for `stylemotion bench`: the same network, losses and optimisers as
crates/model, built from the same ModelConfig (JSON), timed the same way.

Run by the bench with Debian's `python3-torch` (PyTorch 1.13.1, CPU) through /usr/bin/python3:

    /usr/bin/python3 bench/torch_reference.py --config cfg.json --mode train --batch 128 \
        --steps 5 --warmup 2 --threads 2 --expect-params N --expect-disc-params M

It prints one JSON line: torch version, parameter counts and the time of every timed step (ms).
It exits non-zero when a parameter count differs from the expected one (the architectures would
then differ).

What one `train` step is (crates/model/src/step.rs, `Trainer::step`): condition dropout; noise
the clip (q_sample); one generator forward; x0_hat; the discriminator's LSGAN step on real vs the
detached fake (backward, Adam); the generator's terms (noise, foot, root, vel, acc, adv scored by
the updated D through a copy that tracks no weight gradients), read back together; one backward
of the weighted sum; Adam on the model; the EMA update of the model's weights.
An `infer` step is one no-grad forward at the given batch.
"""

import argparse
import json
import math
import statistics
import sys
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


def conv3(c_in, c_out, stride=1):
    return nn.Conv1d(c_in, c_out, 3, stride=stride, padding=1)


def timestep_features(t, dim):
    half = dim // 2
    freqs = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float64) / half).float()
    angles = t.float()[:, None] * freqs[None, :]
    return torch.cat([angles.sin(), angles.cos()], dim=1)


class Conditioning(nn.Module):
    def __init__(self, time_dim, cond_dim, n_contents, n_styles):
        super().__init__()
        self.time_dim = time_dim
        self.time_in = nn.Linear(time_dim, cond_dim)
        self.time_out = nn.Linear(cond_dim, cond_dim)
        self.content = nn.Embedding(n_contents + 1, cond_dim)
        self.style = nn.Embedding(n_styles + 1, cond_dim)

    def forward(self, t, content, style):
        time = self.time_out(F.silu(self.time_in(timestep_features(t, self.time_dim))))
        return F.silu(time + self.content(content) + self.style(style))


class ResBlock(nn.Module):
    def __init__(self, c_in, c_out, cond_dim, groups):
        super().__init__()
        self.c_out = c_out
        self.norm1 = nn.GroupNorm(groups, c_in)
        self.conv1 = conv3(c_in, c_out)
        self.cond = nn.Linear(cond_dim, 2 * c_out)
        self.norm2 = nn.GroupNorm(groups, c_out)
        self.conv2 = conv3(c_out, c_out)
        self.skip = nn.Conv1d(c_in, c_out, 1) if c_in != c_out else None

    def forward(self, x, cond):
        h = self.conv1(F.silu(self.norm1(x)))
        ss = self.cond(cond)[:, :, None]
        scale, shift = ss[:, : self.c_out], ss[:, self.c_out :]
        h = self.norm2(h) * (scale + 1.0) + shift
        h = self.conv2(F.silu(h))
        return h + (self.skip(x) if self.skip is not None else x)


class AttentionBlock(nn.Module):
    def __init__(self, channels, heads, groups):
        super().__init__()
        self.norm = nn.GroupNorm(groups, channels)
        self.mha = nn.MultiheadAttention(channels, heads, dropout=0.0, batch_first=True)

    def forward(self, x):
        h = self.norm(x).transpose(1, 2)
        h, _ = self.mha(h, h, h, need_weights=False)
        return x + h.transpose(1, 2)


class Level(nn.Module):
    def __init__(self, blocks, attention):
        super().__init__()
        self.blocks = nn.ModuleList(blocks)
        self.attention = nn.ModuleList(attention)

    def forward(self, h, cond):
        for i, block in enumerate(self.blocks):
            h = block(h, cond)
            if i < len(self.attention):
                h = self.attention[i](h)
        return h


class Upsample(nn.Module):
    def __init__(self, channels):
        super().__init__()
        self.conv = conv3(channels, channels)

    def forward(self, x):
        return self.conv(torch.repeat_interleave(x, 2, dim=2))


class Head(nn.Module):
    def __init__(self, c_in, hidden, c_out, groups):
        super().__init__()
        self.norm = nn.GroupNorm(groups, c_in)
        self.conv1 = conv3(c_in, hidden)
        self.conv2 = conv3(hidden, c_out)

    def forward(self, x):
        return self.conv2(F.silu(self.conv1(F.silu(self.norm(x)))))


class Model(nn.Module):
    """crates/model/src/unet.rs, for the full variant."""

    def __init__(self, cfg):
        super().__init__()
        net = cfg["net"]
        ch = [m * net["base_channels"] for m in net["channel_mult"]]
        levels, groups, cond_dim = len(ch), net["groups"], net["cond_dim"]

        def level(l, c_in):
            blocks = [ResBlock(c_in if i == 0 else ch[l], ch[l], cond_dim, groups) for i in range(net["res_blocks"])]
            attention = []
            if l in net["attention_levels"]:
                attention = [AttentionBlock(ch[l], net["heads"], groups) for _ in range(net["res_blocks"])]
            return Level(blocks, attention)

        n_in = cfg["n_rot"]
        self.cond = Conditioning(net["time_embed_dim"], cond_dim, cfg["n_contents"], cfg["n_styles"])
        self.input = conv3(n_in, ch[0])
        self.encoder = nn.ModuleList([level(l, ch[0] if l == 0 else ch[l - 1]) for l in range(levels)])
        self.downsample = nn.ModuleList([conv3(ch[l], ch[l], stride=2) for l in range(levels - 1)])
        self.decoder = nn.ModuleList([level(l, ch[l + 1] + ch[l]) for l in reversed(range(levels - 1))])
        self.upsample = nn.ModuleList([Upsample(ch[l + 1]) for l in reversed(range(levels - 1))])
        self.out_norm = nn.GroupNorm(groups, ch[0])
        self.out_conv = conv3(ch[0], n_in)
        self.root_head = Head(ch[0], net["head_channels"], cfg["n_root"], groups)
        self.contact_head = Head(ch[0], net["head_channels"], cfg["n_contact"], groups)
        # NetConfig::noise_skip: sqrt(1 - alpha_bar_t) * x_t added to the predicted noise.
        self.noise_skip = None
        if net.get("noise_skip", False):
            d = cfg["diffusion"]
            betas = torch.linspace(d["beta_start"], d["beta_end"], d["steps"], dtype=torch.float64)
            self.noise_skip = torch.sqrt(1.0 - torch.cumprod(1.0 - betas, dim=0)).float()

    def forward(self, x_t, t, content, style):
        cond = self.cond(t, content, style)
        h = self.input(x_t)
        skips = []
        for l, lev in enumerate(self.encoder):
            h = lev(h, cond)
            if l < len(self.downsample):
                skips.append(h)
                h = self.downsample[l](h)
        for lev, up in zip(self.decoder, self.upsample):
            h = torch.cat([up(h), skips.pop()], dim=1)
            h = lev(h, cond)
        eps = self.out_conv(F.silu(self.out_norm(h)))
        if self.noise_skip is not None:
            eps = eps + x_t * self.noise_skip[t][:, None, None]
        return eps, self.root_head(h), torch.sigmoid(self.contact_head(h))


class Discriminator(nn.Module):
    """crates/model/src/discriminator.rs."""

    def __init__(self, cfg):
        super().__init__()
        c, down = cfg["disc"]["channels"], cfg["disc"]["down"]
        self.input = conv3(cfg["n_rot"] + cfg["n_root"] + cfg["n_contact"], c)
        self.down = nn.ModuleList([conv3(c << i, c << (i + 1), stride=2) for i in range(down)])
        self.output = conv3(c << down, 1)

    def forward(self, x):
        h = F.leaky_relu(self.input(x), 0.2)
        for conv in self.down:
            h = F.leaky_relu(conv(h), 0.2)
        return self.output(h)


def velocity(x):
    return x[:, :, 1:] - x[:, :, :-1]


def per_sample(x):
    return x.flatten(1).mean(dim=1)


def batch_mean(values, weights):
    """crates/model/src/losses.rs `batch_mean`: plain mean, or weighted by ᾱ_t (normalised)."""
    return values.mean() if weights is None else (values * weights).sum() / weights.sum()


def physical(x0_hat, x0, order, form, weights):
    d_hat, d = x0_hat, x0
    for _ in range(order):
        d_hat, d = velocity(d_hat), velocity(d)
    per = per_sample(d_hat**2) if form == "literal" else per_sample((d_hat - d) ** 2)
    return batch_mean(per, weights)


class Trainer:
    def __init__(self, cfg):
        self.cfg = cfg
        self.model = Model(cfg)
        self.disc = Discriminator(cfg)
        tc = cfg["train"]
        adam = lambda params, lr: torch.optim.Adam(
            params, lr=lr, betas=(tc["adam_beta1"], tc["adam_beta2"]), eps=tc["adam_eps"]
        )
        self.opt_model = adam(self.model.parameters(), tc["lr"])
        self.opt_disc = adam(self.disc.parameters(), tc["disc_lr"])
        self.ema = [p.detach().clone() for p in self.model.parameters()]
        self.ema_updates = 0
        d = cfg["diffusion"]
        betas = torch.linspace(d["beta_start"], d["beta_end"], d["steps"], dtype=torch.float64)
        self.alpha_bars = torch.cumprod(1.0 - betas, dim=0)

    def coefficient(self, t, f):
        return f(self.alpha_bars[t]).float()[:, None, None]

    def step(self, batch, gen):
        cfg, w = self.cfg, self.cfg["weights"]
        x0, root, contacts, content, style, t, eps = batch
        p = cfg["train"]["cond_dropout"]
        content = torch.where(torch.rand(len(content), generator=gen) < p, cfg["n_contents"], content)
        style = torch.where(torch.rand(len(style), generator=gen) < p, cfg["n_styles"], style)
        sqrt_ab = self.coefficient(t, torch.sqrt)
        sqrt_1m = self.coefficient(t, lambda ab: torch.sqrt(1.0 - ab))
        x_t = x0 * sqrt_ab + eps * sqrt_1m
        eps_hat, root_hat, contacts_hat = self.model(x_t, t, content, style)
        x0_hat = (x_t - eps_hat * sqrt_1m) * (1.0 / sqrt_ab)
        fake = torch.cat([x0_hat, root_hat, contacts_hat], dim=1)

        real = torch.cat([x0, root, contacts], dim=1)
        d_loss = ((self.disc(real) - 1.0) ** 2).mean() + (self.disc(fake.detach()) ** 2).mean()
        losses = {"disc": d_loss.item()}
        self.opt_disc.zero_grad(set_to_none=True)
        d_loss.backward()
        self.opt_disc.step()

        weights = self.alpha_bars[t].float() if cfg["train"]["alpha_bar_weighting"] else None
        terms = {
            "noise": (F.mse_loss(eps_hat, eps), w["noise"]),
            "foot": (F.mse_loss(contacts_hat, contacts), w["foot"]),
            "root": (F.mse_loss(root_hat, root), w["root"]),
            "vel": (physical(x0_hat, x0, 1, cfg["physical_form"], weights), w["vel"]),
            "acc": (physical(x0_hat, x0, 2, cfg["physical_form"], weights), w["acc"]),
        }
        # L_adv reaches the generator through D's input only: D's step is already taken.
        self.disc.requires_grad_(False)
        terms["adv"] = (batch_mean(per_sample((self.disc(fake) - 1.0) ** 2), weights), w["adv"])
        self.disc.requires_grad_(True)
        total = sum(value * weight for value, weight in terms.values())
        self.opt_model.zero_grad(set_to_none=True)
        total.backward()
        self.opt_model.step()
        values = torch.stack([v.detach() for v, _ in terms.values()] + [total.detach()]).tolist()
        losses.update(zip(list(terms) + ["total"], values))

        n = self.ema_updates
        decay = min(cfg["train"]["ema_decay"], (1.0 + n) / (10.0 + n))
        with torch.no_grad():
            for avg, theta in zip(self.ema, self.model.parameters()):
                avg.mul_(decay).add_(theta, alpha=1.0 - decay)
        self.ema_updates += 1
        return losses


def random_batch(cfg, b, gen):
    frames = cfg["window"]
    randn = lambda c: torch.randn(b, c, frames, generator=gen)
    contacts = (torch.rand(b, cfg["n_contact"], frames, generator=gen) < 0.5).float()
    content = torch.randint(cfg["n_contents"], (b,), generator=gen)
    style = torch.randint(cfg["n_styles"], (b,), generator=gen)
    t = torch.randint(cfg["diffusion"]["steps"], (b,), generator=gen)
    return randn(cfg["n_rot"]), randn(cfg["n_root"]), contacts, content, style, t, randn(cfg["n_rot"])


def count(module):
    return sum(p.numel() for p in module.parameters())


def supported(cfg):
    """The reference implements the full model with every term on (ᾱ_t weighting or not)."""
    terms = cfg["terms"]
    return cfg["variant"] == "full" and all(terms[k] for k in ("foot", "root", "physical", "disc"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", required=True, help="a ModelConfig as JSON (serde layout)")
    ap.add_argument("--mode", choices=["train", "infer"], required=True)
    ap.add_argument("--batch", type=int, required=True)
    ap.add_argument("--steps", type=int, required=True)
    ap.add_argument("--warmup", type=int, required=True)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--expect-params", type=int)
    ap.add_argument("--expect-disc-params", type=int)
    args = ap.parse_args()

    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    with open(args.config) as f:
        cfg = json.load(f)
    if not supported(cfg):
        sys.exit("torch_reference.py: only the full variant with every term on and no ᾱ weighting")
    gen = torch.Generator().manual_seed(args.seed + 1)
    trainer = Trainer(cfg)
    params, disc_params = count(trainer.model), count(trainer.disc)
    out = {"torch": torch.__version__, "threads": torch.get_num_threads(), "params": params, "disc_params": disc_params}
    for name, want, got in [("model", args.expect_params, params), ("discriminator", args.expect_disc_params, disc_params)]:
        if want is not None and want != got:
            print(json.dumps(out))
            sys.exit(f"torch_reference.py: {name} has {got} parameters, the Rust one {want}")

    times, losses = [], None
    if args.mode == "infer":
        trainer.model.eval()
    for i in range(args.warmup + args.steps):
        batch = random_batch(cfg, args.batch, gen)
        start = time.perf_counter()
        if args.mode == "train":
            losses = trainer.step(batch, gen)
        else:
            x_t, _, _, content, style, t, _ = batch
            with torch.no_grad():
                eps_hat, _, _ = trainer.model(x_t, t, content, style)
                eps_hat.sum().item()
        ms = (time.perf_counter() - start) * 1e3
        if i >= args.warmup:
            times.append(ms)
    out.update({"times_ms": times, "median_ms": statistics.median(times), "last_losses": losses})
    print(json.dumps(out))


if __name__ == "__main__":
    main()
