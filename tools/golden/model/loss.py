#!/usr/bin/env python3
"""Dual-domain loss golden for pdnav-model (crates/pdnav-model/tests/fixtures/loss/dual_domain_golden.json).

torch 2.15.0 in float64, from torch primitives only (``F.huber_loss`` with mean reduction,
``torch.vmap(F.cosine_similarity)`` per axis), written from the paper's equations and the authors'
effective settings; no pdnav code. ``--numpy-oracle`` runs the same arithmetic in numpy instead
(agrees to ~1e-14 relative).

Per modality m (channels 0-2 velocity, 3-5 angular velocity), with scale s, Huber threshold δ:
  ℓ1 spectrum        Huber(ŷ_f/s, y_f/s)
  ℓ2 integral        Huber(Σ_t ŷ·dt / s, Σ_t y·dt / s)            (per window and axis)
  ℓ3 time            Huber(time_factor·ŷ_t/s, time_factor·y_t/s)
  ℓ4 time cosine     Huber(similarity_factor·S_t/s, 0), S_t = mean over batch and axes of
                     1 − cos(ŷ_t, y_t) along the 100 samples
  ℓ5 spectrum cosine the same on the spectrum flattened to (B, 3, 256)
  total = Σ_m Σ_k exp(−s_mk)·ℓ_mk + s_mk with the fixed log_vars below.

Usage: python3 tools/golden/model/loss.py [--out DIR] [--check] [--numpy-oracle]
"""
import json
import sys
from pathlib import Path

import numpy as np

# common.py (the helpers every script here shares) is in tools/golden/, one level up: put that
# folder on sys.path, so that the import works from the repository root or from any other folder.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import Fixtures, f32, parser  # noqa: E402

FIXTURES = Fixtures("pdnav-model", "loss")
SEED = 7
SPEC, TIME = (2, 6, 16, 8, 2), (2, 6, 100)
LOG_VARS = [[0.1, -0.2, 0.3, -0.4, 0.5], [-0.6, 0.7, -0.8, 0.9, -1.0]]
CASES = {
    "authors": {"scale": 0.001, "delta": 0.001, "time_factor": 10.0, "similarity_factor": 10.0, "dt": 0.01},
    "paper": {"scale": 0.001, "delta": 0.001, "time_factor": 10.0, "similarity_factor": 1.0, "dt": 0.01},
    "custom": {"scale": 0.5, "delta": 0.3, "time_factor": 2.0, "similarity_factor": 3.0, "dt": 0.01},
}
TERMS = ["spectrum", "integral", "time", "time_cosine", "spectrum_cosine"]


# ---------------------------------------------------------------------------------------------

def draw_inputs(rng):
    """The four input tensors, float64 before rounding; the VAE golden continues from this rng."""
    target_spec = 0.2 * rng.standard_normal(SPEC)
    pred_spec = target_spec + 0.05 * rng.standard_normal(SPEC)
    target_time = rng.standard_normal(TIME)
    pred_time = target_time + 0.2 * rng.standard_normal(TIME)
    # small residuals in the first 4 bins of sample 0, so Huber's quadratic branch is reached
    pred_spec[0, :, :4] = target_spec[0, :, :4] + 0.01 * rng.standard_normal((6, 4, 8, 2))
    return {"pred_spec": f32(pred_spec), "target_spec": f32(target_spec),
            "pred_time": f32(pred_time), "target_time": f32(target_time)}


def parts_numpy(x, c):
    def huber(a, b, d):
        r = np.abs(a - b)
        return float(np.where(r < d, 0.5 * r * r, d * (r - 0.5 * d)).mean())

    def dissim(a, b):
        dot = (a * b).sum(-1)
        na, nb = np.sqrt((a * a).sum(-1)), np.sqrt((b * b).sum(-1))
        return float((1.0 - dot / np.maximum(na * nb, 1e-8)).mean())

    s, d, tf, sf, dt = c["scale"], c["delta"], c["time_factor"], c["similarity_factor"], c["dt"]
    out = {}
    for m, name in enumerate(["velocity", "angular_velocity"]):
        ax = slice(3 * m, 3 * m + 3)
        P, T = x["pred_spec"][:, ax], x["target_spec"][:, ax]
        p, t = x["pred_time"][:, ax], x["target_time"][:, ax]
        vals = [huber(P / s, T / s, d),
                huber(p.sum(-1) * dt / s, t.sum(-1) * dt / s, d),
                huber(tf * p / s, tf * t / s, d),
                huber(sf * dissim(p, t) / s, 0.0, d),
                huber(sf * dissim(P.reshape(2, 3, -1), T.reshape(2, 3, -1)) / s, 0.0, d)]
        out.update({f"{name}/{k}": v for k, v in zip(TERMS, vals)})
    return out


def parts_torch(x, c):
    import torch
    import torch.nn.functional as F

    X = {k: torch.tensor(v, dtype=torch.float64) for k, v in x.items()}
    s, d, tf, sf, dt = c["scale"], c["delta"], c["time_factor"], c["similarity_factor"], c["dt"]
    cos_per_axis = torch.vmap(F.cosine_similarity, in_dims=1, out_dims=1)  # (B, 3, n) -> (B, 3)
    out = {}
    for m, name in enumerate(["velocity", "angular_velocity"]):
        P, T = X["pred_spec"][:, 3 * m:3 * m + 3], X["target_spec"][:, 3 * m:3 * m + 3]
        p, t = X["pred_time"][:, 3 * m:3 * m + 3], X["target_time"][:, 3 * m:3 * m + 3]
        s_t = (1 - cos_per_axis(p, t)).mean()
        s_f = (1 - cos_per_axis(P.reshape(2, 3, -1), T.reshape(2, 3, -1))).mean()
        zero = torch.zeros((), dtype=torch.float64)
        vals = [F.huber_loss(P / s, T / s, delta=d),
                F.huber_loss(p.sum(-1) * dt / s, t.sum(-1) * dt / s, delta=d),
                F.huber_loss(tf * p / s, tf * t / s, delta=d),
                F.huber_loss(sf * s_t / s, zero, delta=d),
                F.huber_loss(sf * s_f / s, zero, delta=d)]
        out.update({f"{name}/{k}": float(v) for k, v in zip(TERMS, vals)})
    return out


def make(numpy_oracle):
    x = draw_inputs(np.random.default_rng(SEED))
    parts_of = parts_numpy if numpy_oracle else parts_torch
    cases = {}
    for key, cfg in CASES.items():
        parts = parts_of(x, cfg)
        ref = parts_numpy(x, cfg)
        assert all(abs(parts[k] - ref[k]) <= 1e-12 * max(1.0, abs(ref[k])) for k in ref), key
        total = 0.0
        for m, name in enumerate(["velocity", "angular_velocity"]):
            for k, term in enumerate(TERMS):
                lv = LOG_VARS[m][k]
                total += float(np.exp(-lv)) * parts[f"{name}/{term}"] + lv
        cases[key] = {"config": dict(cfg), "total": total, "parts": parts}
    out = {"description": "dual-domain loss, torch float64 oracle", "batch": 2,
           **{k: x[k].ravel().tolist() for k in ["pred_spec", "target_spec", "pred_time", "target_time"]},
           "log_vars": LOG_VARS, "cases": cases}
    return json.dumps(out)


def main():
    p = parser(__doc__)
    p.add_argument("--numpy-oracle", action="store_true", help="numpy instead of torch")
    a = p.parse_args()
    FIXTURES.finish("dual_domain_golden.json", make(a.numpy_oracle), a.out, a.check)


if __name__ == "__main__":
    sys.exit(main())
