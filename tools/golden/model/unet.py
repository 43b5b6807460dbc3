#!/usr/bin/env python3
"""Golden numbers for pdnav-model's conditional 3D UNet (crates/pdnav-model/tests/fixtures/unet).

PyTorch 2.15.0 (CPU) and diffusers 0.43.0 ``UNet3DConditionModel`` (the authors pin 0.36.0; 0.43.0
gives the same parameter counts and FLOPs). Every configuration: ``in_channels = 24``,
``out_channels = 12``, cross-attention down and up blocks only. Writes

* ``reference_counts.json``   parameter counts (total and per top-level module) and FLOPs of one
  forward pass at batch 1 (``torch.utils.flop_counter.FlopCounterMode``, FLOPs = 2·MAC), split
  into convolution, linear (addmm + mm) and scaled-dot-product attention, for the paper geometry
  (8 frames of 4×4, 78 context tokens, timestep 999) and an odd one (3 frames of 5×3, 7 tokens);
* ``micro_weights.safetensors`` the ``micro`` model's state_dict (``torch.manual_seed(1234)``), every
  bias and every all-zero / all-one parameter redrawn as 0.2·N(0,1) / 1 + 0.2·N(0,1);
* ``micro_io.safetensors``    inputs (N(0,1), ``torch.Generator`` seeded 99) and eval-mode outputs
  of that model, cases ``batch`` and ``odd``.

The counts and FLOPs are fully determined by the configurations. For the two safetensors files the
README gives the recipe but not the order of the random draws; this script uses the natural order
(parameters in ``named_parameters()`` order from the global generator; per case sample, then
context). ``--check`` reports whether the committed tensors are reproduced; if they are not, keep
the committed files (the tests only need the weights and their outputs to agree) or regenerate
both together. ``--only counts`` skips the two binary files.

Usage: python3 tools/golden/model/unet.py [--out DIR] [--check] [--only counts weights]
"""
import json
import sys
from pathlib import Path

# common.py (the helpers every script here shares) is in tools/golden/, one level up: put that
# folder on sys.path, so that the import works from the repository root or from any other folder.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import Fixtures, parser  # noqa: E402

FIXTURES = Fixtures("pdnav-model", "unet")

DOWN, UP = "CrossAttnDownBlock3D", "CrossAttnUpBlock3D"
#        block_out_channels, norm_num_groups, cross_attention_dim, attention_head_dim, layers
PRESETS = {
    "paper": ((128, 256), 32, 512, 64, 1),
    "small": ((32, 64), 8, 256, 32, 1),
    "tiny": ((16, 32), 8, 32, 8, 1),
    "micro": ((8, 16), 4, 8, 4, 1),
    "micro3": ((8, 16, 24), 4, 8, 4, 2),
}
GEOMETRIES = {"paper": ((8, 4, 4), 78, 999), "odd": ((3, 5, 3), 7, 999)}


# ---------------------------------------------------------------------------------------------

def unet_config(name):
    channels, groups, cross, head, layers = PRESETS[name]
    n = len(channels)
    return {"in_channels": 24, "out_channels": 12, "down_block_types": [DOWN] * n, "up_block_types": [UP] * n,
            "layers_per_block": layers, "block_out_channels": list(channels), "norm_num_groups": groups,
            "cross_attention_dim": cross, "attention_head_dim": head}


def build(name):
    from diffusers import UNet3DConditionModel

    cfg = unet_config(name)
    model = UNet3DConditionModel(**{**cfg, "down_block_types": tuple(cfg["down_block_types"]),
                                    "up_block_types": tuple(cfg["up_block_types"]),
                                    "block_out_channels": tuple(cfg["block_out_channels"])})
    return model.eval()


def flops(model, cross, frames_hw, tokens, timestep):
    import torch
    from torch.utils.flop_counter import FlopCounterMode

    f, h, w = frames_hw
    sample = torch.randn(1, 24, f, h, w)
    context = torch.randn(1, tokens, cross)
    counter = FlopCounterMode(display=False)
    with torch.no_grad(), counter:
        model(sample, torch.tensor(timestep), encoder_hidden_states=context)
    split = {"convolution": 0, "linear": 0, "attention": 0}
    for op, n in counter.get_flop_counts()["Global"].items():
        name = str(op)  # e.g. "aten.convolution", "aten.addmm", "aten.mm"
        if "convolution" in name:
            split["convolution"] += n
        elif name in ("aten.addmm", "aten.mm"):
            split["linear"] += n
        elif "attention" in name:  # the scaled_dot_product_* kernels
            split["attention"] += n
        else:
            raise SystemExit(f"unexpected FLOP-counted op {name}: extend the split")
    total = counter.get_total_flops()
    assert total == sum(split.values()), (total, split)
    return {"total": int(total), **{k: int(v) for k, v in split.items()}}


def block_params(model):
    names = ["time_embedding", "conv_in", "transformer_in"]
    names += [f"down_blocks.{i}" for i in range(len(model.down_blocks))]
    names += ["mid_block"] + [f"up_blocks.{i}" for i in range(len(model.up_blocks))]
    names += ["conv_norm_out", "conv_out"]
    mods = dict(model.named_modules())
    return {n: int(sum(p.numel() for p in mods[n].parameters())) for n in names}


def make_counts():
    import diffusers
    import torch

    out = {"tool": f"torch {torch.__version__}, diffusers {diffusers.__version__}", "configs": {}}
    for name in PRESETS:
        torch.manual_seed(0)
        model = build(name)
        cross = PRESETS[name][2]
        out["configs"][name] = {
            "config": unet_config(name),
            "num_params": int(sum(p.numel() for p in model.parameters())),
            "block_params": block_params(model),
            "flops": {g: flops(model, cross, *geo) for g, geo in GEOMETRIES.items()},
        }
    return json.dumps(out, indent=1)


def make_micro():
    import torch

    torch.manual_seed(1234)
    model = build("micro")
    with torch.no_grad():
        for name, p in model.named_parameters():
            if name.endswith("bias") or bool((p == 0).all()):
                p.copy_(0.2 * torch.randn_like(p))
            elif bool((p == 1).all()):
                p.copy_(1 + 0.2 * torch.randn_like(p))
    weights = {k: v.detach().contiguous() for k, v in model.state_dict().items()}

    g = torch.Generator().manual_seed(99)
    io = {}
    for case, shape, timesteps, tokens in [("batch", (2, 24, 8, 4, 4), torch.tensor([999.0, 17.0]), 78),
                                           ("odd", (1, 24, 3, 5, 3), torch.tensor(500.0), 7)]:
        sample = torch.randn(shape, generator=g)
        context = torch.randn(shape[0], tokens, 8, generator=g)
        with torch.no_grad():
            expected = model(sample, timesteps, encoder_hidden_states=context).sample
        io[f"{case}.sample"] = sample
        io[f"{case}.timesteps"] = timesteps.reshape(-1)  # the 0-dim timestep is stored as length 1
        io[f"{case}.context"] = context
        io[f"{case}.expected"] = expected.contiguous()
    return weights, io


def main():
    p = parser(__doc__, files=True)
    p.add_argument("--only", nargs="+", choices=["counts", "weights"], default=["counts", "weights"])
    a = p.parse_args()
    if "counts" in a.only:
        FIXTURES.finish("reference_counts.json", make_counts(), a.out, a.check)
    if "weights" in a.only:
        weights, io = make_micro()
        FIXTURES.finish_tensors("micro_weights.safetensors", weights, a.out, a.check)
        FIXTURES.finish_tensors("micro_io.safetensors", io, a.out, a.check)


if __name__ == "__main__":
    sys.exit(main())
