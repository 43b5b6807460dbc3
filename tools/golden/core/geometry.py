#!/usr/bin/env python3
"""Golden numbers for pdnav-core's geometry module (crates/pdnav-core/tests/fixtures/geometry).

Writes ``smooth_rotation.json``: a random smooth rotation series, its true angular velocities in
the world and body frames, and its step-by-step integration, all with
``scipy.spatial.transform.Rotation`` (reference: scipy 1.17.1, numpy 2.4.6). No pdnav code.

Usage: python3 tools/golden/core/geometry.py [--out DIR] [--check]
"""
import json
import sys
from pathlib import Path

import numpy as np

# common.py (the helpers every script here shares) is in tools/golden/, one level up: put that
# folder on sys.path, so that the import works from the repository root or from any other folder.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import Fixtures, parser  # noqa: E402

FIXTURES = Fixtures("pdnav-core", "geometry")

N, DT, SEED, EPS = 240, 0.01, 20240611, 1e-5


# ---------------------------------------------------------------------------------------------

def make():
    import scipy
    from scipy.spatial.transform import Rotation as R

    rng = np.random.default_rng(SEED)
    # rotation vector r(t): each component a sum of three sinusoids, [component, term]
    amp = rng.uniform(0.1, 0.5, (3, 3))
    freq = rng.uniform(0.2, 1.0, (3, 3))  # Hz: angular frequencies 2π·(0.2–1.0)
    phase = rng.uniform(0.0, 2 * np.pi, (3, 3))
    t = 0.01 * np.arange(N) + rng.uniform(-0.002, 0.002, N)  # ±2 ms jitter on 100 Hz
    r0 = R.random(random_state=7)

    def rot(tv):
        tv = np.atleast_1d(tv)
        rv = np.stack([(amp[c][None, :] * np.sin(2 * np.pi * freq[c][None, :] * tv[:, None]
                                                 + phase[c][None, :])).sum(1) for c in range(3)], 1)
        return r0 * R.from_rotvec(rv)  # device -> world

    rt = rot(t)
    flipped = rng.random(N) < 0.3  # about 30 % of the quaternions negated
    q = rt.as_quat()
    q = np.where(flipped[:, None], -q, q)

    rp, rm = rot(t + EPS), rot(t - EPS)
    omega_world = (rp * rm.inv()).as_rotvec() / (2 * EPS)
    omega_body = (rm.inv() * rp).as_rotvec() / (2 * EPS)
    assert np.abs(rt.apply(omega_body) - omega_world).max() < 1e-8

    world, body = [rt[0]], [rt[0]]
    for i in range(N - 1):
        world.append(R.from_rotvec(omega_world[i] * DT) * world[-1])  # R_{i+1} = Exp(ω_i dt) R_i
        body.append(body[-1] * R.from_rotvec(omega_body[i] * DT))    # R_{i+1} = R_i Exp(ω_b,i dt)

    out = {
        "generator": f"scipy {scipy.__version__}, numpy {np.__version__}",
        "dt_nominal": DT,
        "t": t.tolist(),
        "quat_xyzw": q.tolist(),
        "sign_flipped": flipped.tolist(),
        "omega_world": omega_world.tolist(),
        "omega_body": omega_body.tolist(),
        "integrated_world_xyzw": [r.as_quat().tolist() for r in world],
        "integrated_body_xyzw": [r.as_quat().tolist() for r in body],
    }
    return json.dumps(out, separators=(",", ":"))


def main():
    p = parser(__doc__)
    a = p.parse_args()
    FIXTURES.finish("smooth_rotation.json", make(), a.out, a.check)


if __name__ == "__main__":
    sys.exit(main())
