#!/usr/bin/env python3
"""ControlVAE loss golden for pdnav-model's VAE (crates/pdnav-model/tests/fixtures/vae/vae_loss_golden.json).

torch 2.15.0 in float64 (``F.mse_loss``, ``F.huber_loss``), from the objective in the project's
notes (docs/MODEL.md), no pdnav code; ``--numpy-oracle`` does the same arithmetic in numpy.

* time MSE of accel in units of 1e-4 m/s² and of gyro in units of 0.01° (in rad);
* spectrum Huber of accel and gyro with arguments ×1e3 and δ = 1e-3;
* Kendall weighting Σ exp(−s_i)·ℓ_i + s_i with log_vars (time acc, time gyro, spectrum acc,
  spectrum gyro) = (0.2, −0.1, 0.05, −0.3);
* KL = batch mean of the summed KL, divided by the latent size (8 here); ``total_hold_beta1`` adds
  1·KL;
* one PI controller step (kp 0.01, ki 1e-4, target 0.1, β from 1, β ← clamp(β·exp(clamp(kp·e +
  ki·Σe, ±2)), 1e-5, 1000) with e = KL − target) gives ``beta_after_update`` and ``total_update``.

The inputs continue the random stream of the dual-domain loss golden (numpy default_rng(7)):
that generator drew its inputs first, so this script draws and discards them.

Usage: python3 tools/golden/model/vae.py [--out DIR] [--check] [--numpy-oracle]
"""
import json
import math
import sys
from pathlib import Path

import numpy as np

# common.py (the helpers every script here shares) is in tools/golden/, one level up: put that
# folder on sys.path, so that the import works from the repository root or from any other folder.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import Fixtures, f32, parser  # noqa: E402

FIXTURES = Fixtures("pdnav-model", "vae")
SEED = 7
SPEC, TIME, LATENT = (2, 6, 16, 8, 2), (2, 6, 100), 8
LOG_VARS = [0.2, -0.1, 0.05, -0.3]
ACC_UNIT, GYRO_UNIT = 1e-4, 0.01 / 180.0 * math.pi
SPEC_SCALE, SPEC_DELTA = 1e-3, 1e-3
KP, KI, TARGET_KL, BETA0, BETA_MIN, BETA_MAX, MAX_STEP = 0.01, 1e-4, 0.1, 1.0, 1e-5, 1000.0, 2.0


# ---------------------------------------------------------------------------------------------

def draw_inputs():
    rng = np.random.default_rng(SEED)
    # the dual-domain loss golden's draws (tools/golden/model/loss.py), in its order
    rng.standard_normal(SPEC), rng.standard_normal(SPEC)
    rng.standard_normal(TIME), rng.standard_normal(TIME)
    rng.standard_normal((6, 4, 8, 2))
    spec = 0.2 * rng.standard_normal(SPEC)
    recon_spec = spec + 0.05 * rng.standard_normal(SPEC)
    time = rng.standard_normal(TIME)
    recon_time = time + 1e-3 * rng.standard_normal(TIME)
    mu = 0.5 * rng.standard_normal((2, LATENT))
    logvar = 0.3 * rng.standard_normal((2, LATENT))
    return {k: f32(v) for k, v in [("recon_spec", recon_spec), ("spec", spec), ("recon_time", recon_time),
                                   ("time", time), ("mu", mu), ("logvar", logvar)]}


def terms_numpy(x):
    def huber(a, b, d):
        r = np.abs(a - b)
        return float(np.where(r < d, 0.5 * r * r, d * (r - 0.5 * d)).mean())

    rt, t, rs, s = x["recon_time"], x["time"], x["recon_spec"], x["spec"]
    mu, lv = x["mu"], x["logvar"]
    return {"time_acc": float(((rt[:, :3] / ACC_UNIT - t[:, :3] / ACC_UNIT) ** 2).mean()),
            "time_gyro": float(((rt[:, 3:] / GYRO_UNIT - t[:, 3:] / GYRO_UNIT) ** 2).mean()),
            "spectrum_acc": huber(rs[:, :3] / SPEC_SCALE, s[:, :3] / SPEC_SCALE, SPEC_DELTA),
            "spectrum_gyro": huber(rs[:, 3:] / SPEC_SCALE, s[:, 3:] / SPEC_SCALE, SPEC_DELTA),
            "kl": float((-0.5 * (1 + lv - mu ** 2 - np.exp(lv)).sum(1)).mean() / LATENT)}


def terms_torch(x):
    import torch
    import torch.nn.functional as F

    X = {k: torch.tensor(v, dtype=torch.float64) for k, v in x.items()}
    rt, t, rs, s = X["recon_time"], X["time"], X["recon_spec"], X["spec"]
    mu, lv = X["mu"], X["logvar"]
    kl = (-0.5 * torch.sum(1 + lv - mu.pow(2) - lv.exp(), dim=1)).mean() / LATENT
    return {"time_acc": float(F.mse_loss(rt[:, :3] / ACC_UNIT, t[:, :3] / ACC_UNIT)),
            "time_gyro": float(F.mse_loss(rt[:, 3:] / GYRO_UNIT, t[:, 3:] / GYRO_UNIT)),
            "spectrum_acc": float(F.huber_loss(rs[:, :3] / SPEC_SCALE, s[:, :3] / SPEC_SCALE, delta=SPEC_DELTA)),
            "spectrum_gyro": float(F.huber_loss(rs[:, 3:] / SPEC_SCALE, s[:, 3:] / SPEC_SCALE, delta=SPEC_DELTA)),
            "kl": float(kl)}


def make(numpy_oracle):
    x = draw_inputs()
    terms = terms_numpy(x) if numpy_oracle else terms_torch(x)
    ref = terms_numpy(x)
    assert all(abs(terms[k] - ref[k]) <= 1e-12 * max(1.0, abs(ref[k])) for k in ref)
    recon = [terms[k] for k in ["time_acc", "time_gyro", "spectrum_acc", "spectrum_gyro"]]

    def total(beta):
        return beta * terms["kl"] + sum(math.exp(-s) * r + s for s, r in zip(LOG_VARS, recon))

    error = terms["kl"] - TARGET_KL
    integral = error  # first step
    step = min(max(KP * error + KI * integral, -MAX_STEP), MAX_STEP)
    beta = min(max(BETA0 * math.exp(step), BETA_MIN), BETA_MAX)
    out = {"description": f"VAE (ControlVAE) loss, torch float64 oracle, latent {LATENT}", "batch": 2,
           "latent": LATENT, **{k: v.ravel().tolist() for k, v in x.items()}, "log_vars": LOG_VARS,
           **terms, "total_hold_beta1": total(1.0), "beta_after_update": beta, "total_update": total(beta)}
    return json.dumps(out)


def main():
    p = parser(__doc__)
    p.add_argument("--numpy-oracle", action="store_true", help="numpy instead of torch")
    a = p.parse_args()
    FIXTURES.finish("vae_loss_golden.json", make(a.numpy_oracle), a.out, a.check)


if __name__ == "__main__":
    sys.exit(main())
