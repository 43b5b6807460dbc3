#!/usr/bin/env python3
"""Golden numbers for pdnav-core's geometry module (crates/pdnav-core/tests/fixtures/geometry).

Writes ``smooth_rotation.json``: a random smooth rotation series, its true angular velocities in
the world and body frames, and its step-by-step integration, all with
``scipy.spatial.transform.Rotation`` (reference: scipy 1.17.1, numpy 2.4.6). No pdnav code.

Usage: python3 tools/golden/core/geometry.py [--out DIR] [--check]
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[3]
CRATE, FAMILY = "pdnav-core", "geometry"

N, DT, SEED, EPS = 240, 0.01, 20240611, 1e-5


# ---------------------------------------------------------------------------------------------
# shared helpers (each golden script carries its own copy so that it stays self-contained)

def fixture_dir():
    """The fixture folder the tests read (found wherever tests/ has been reorganised)."""
    found = sorted(REPO.glob(f"crates/{CRATE}/tests/**/fixtures/{FAMILY}"))
    return found[0] if found else REPO / "crates" / CRATE / "tests" / "fixtures" / FAMILY


def max_diff(a, b, where="$"):
    """Largest absolute difference between two JSON values (structure must agree)."""
    if isinstance(a, dict):
        if not isinstance(b, dict) or set(a) != set(b):
            raise ValueError(f"{where}: keys differ")
        return max([max_diff(a[k], b[k], f"{where}.{k}") for k in a] or [0.0])
    if isinstance(a, list):
        if not isinstance(b, list) or len(a) != len(b):
            raise ValueError(f"{where}: lengths differ")
        return max([max_diff(x, y, f"{where}[{i}]") for i, (x, y) in enumerate(zip(a, b))] or [0.0])
    if isinstance(a, str):
        if a != b:  # provenance strings (versions) may differ
            print(f"  note {where}: {a!r} (committed {b!r})")
        return 0.0
    if isinstance(a, bool) or a is None:
        if a != b:
            raise ValueError(f"{where}: {a!r} != {b!r}")
        return 0.0
    return abs(float(a) - float(b))


def finish(name, text, out_dir, check):
    target = fixture_dir() / name
    if check:
        committed = target.read_text()
        if committed == text:
            print(f"{name}: identical to the committed file")
        else:
            d = max_diff(json.loads(text), json.loads(committed))
            print(f"{name}: differs from the committed file, max |difference| {d:.3e}")
        return
    path = Path(out_dir) / name if out_dir else target
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    print(f"wrote {path}")


def f32(a):
    """Round to float32 and widen back (the Rust API takes f32)."""
    return np.asarray(a, dtype=np.float32).astype(np.float64)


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
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", help="write here instead of the fixture folder")
    p.add_argument("--check", action="store_true", help="compare with the committed file, write nothing")
    a = p.parse_args()
    finish("smooth_rotation.json", make(), a.out, a.check)


if __name__ == "__main__":
    sys.exit(main())
