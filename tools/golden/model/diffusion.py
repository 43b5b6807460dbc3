#!/usr/bin/env python3
"""DPM-Solver++ golden values for pdnav-model's diffusion module
(crates/pdnav-model/tests/fixtures/diffusion/diffusers_dpmsolver.json).

diffusers 0.43.0 and torch 2.15.0 (CPU, float32): ``DPMSolverMultistepScheduler`` with the authors'
settings (docs/MODEL.md, authors' code §9), every other argument at its default (dpmsolver++,
midpoint, linspace spacing, final sigma zero). Needs torch and diffusers; nothing else of the
project. The stand-in x0 "model" of the sampling loops is ``tanh(x)·(1 − 0.5·t/1000) + 0.1·t/1000``.

Usage: python3 tools/golden/model/diffusion.py [--out DIR] [--check]
"""
import json
import sys
from pathlib import Path

# common.py (the helpers every script here shares) is in tools/golden/, one level up: put that
# folder on sys.path, so that the import works from the repository root or from any other folder.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import Fixtures, parser  # noqa: E402

FIXTURES = Fixtures("pdnav-model", "diffusion")
SEED = 20240607
SHAPE = (2, 3, 4)
CONFIG = {"num_train_timesteps": 1000, "beta_schedule": "squaredcos_cap_v2", "solver_order": 2,
          "prediction_type": "sample", "lower_order_final": True, "rescale_betas_zero_snr": True}
ADD_NOISE_T = [[0, 999], [10, 500], [250, 998], [1, 750]]
SAMPLING = [(n, {}) for n in [1, 2, 3, 4, 5, 6, 10, 25, 50]] + [(5, {"solver_order": 1}), (25, {"solver_order": 1})]


# ---------------------------------------------------------------------------------------------

def make():
    import diffusers
    import torch
    from diffusers import DPMSolverMultistepScheduler

    def scheduler(**overrides):
        return DPMSolverMultistepScheduler(**{**CONFIG, **overrides})

    def flat(t):
        return [float(v) for v in t.detach().to(torch.float64).reshape(-1)]  # float32 widened

    g = torch.Generator().manual_seed(SEED)
    x_t = torch.randn(SHAPE, generator=g, dtype=torch.float32)
    x0 = torch.randn(SHAPE, generator=g, dtype=torch.float32)
    noise = torch.randn(SHAPE, generator=g, dtype=torch.float32)

    base = scheduler()
    out = {"generator": f"diffusers {diffusers.__version__}, torch {torch.__version__}", "config": CONFIG,
           "betas": flat(base.betas), "alphas_cumprod": flat(base.alphas_cumprod),
           # before set_timesteps: sigma = sqrt((1 - ᾱ_t) / ᾱ_t) indexed by training timestep t
           "sigmas_train": flat(base.sigmas),
           "shape": list(SHAPE), "x_T": flat(x_t), "x0": flat(x0), "noise": flat(noise)}

    # Before set_timesteps diffusers looks a timestep value v up at sigma index 999 - v (its
    # timestep list is 999..0), so 999 - t is passed to noise at the level of t.
    out["add_noise"] = [
        {"timesteps": ts,
         "noisy": flat(scheduler().add_noise(x0, noise, torch.tensor([999 - t for t in ts])))}
        for ts in ADD_NOISE_T]
    # the authors' training call: t = 0 before set_timesteps, i.e. the largest noise level
    out["authors_quirk_t0"] = flat(scheduler().add_noise(x0, noise, torch.tensor([0, 0])))

    def model(x, t):
        t = int(t)
        return torch.tanh(x) * (1 - 0.5 * t / 1000) + 0.1 * t / 1000

    out["sampling"] = []
    for n, overrides in SAMPLING:
        s = scheduler(**overrides)
        s.set_timesteps(n)
        x = x_t.clone()
        for t in s.timesteps:
            x = s.step(model(x, t), t, x).prev_sample
        out["sampling"].append({"steps": n, "overrides": overrides,
                                "timesteps": [int(t) for t in s.timesteps],
                                "sigmas": flat(s.sigmas), "output": flat(x)})

    by_steps = {}
    for n in range(1, 51):
        s = scheduler()
        s.set_timesteps(n)
        by_steps[str(n)] = [int(t) for t in s.timesteps]
    out["timesteps_by_steps"] = by_steps
    return json.dumps(out, indent=1)


def main():
    p = parser(__doc__)
    a = p.parse_args()
    FIXTURES.finish("diffusers_dpmsolver.json", make(), a.out, a.check)


if __name__ == "__main__":
    sys.exit(main())
