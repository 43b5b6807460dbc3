#!/usr/bin/env python3
"""Golden numbers for pdnav-core's metrics (crates/pdnav-core/tests/fixtures/metrics).

Writes two files:

* ``evo_v1_02_medium.json``  evo 1.38.1 APE/RPE on the real EuRoC V1_02_medium ground truth and a
  deterministically perturbed estimate, plus numpy versions of the RoNIN, authors' and paper
  formulas (``numpy_protocols_unaligned``). Needs the data set: ``--shared DIR`` (default
  ``$PDNAV_SHARED_DATA``, else ``shared/data`` beside the checkout, as the tests search) must hold
  ``euroc/V1_02_medium/mav0/state_groundtruth_estimate0/data.csv``.
* ``umeyama_reflection.json`` evo's ``umeyama_alignment`` on six mirrored points.

The estimate is built with the same arithmetic, in the same order, as
``tests/**/metrics_support/euroc_perturbed.rs``, so both sides read identical TUM numbers.

Usage: python3 tools/golden/core/metrics.py [--out DIR] [--check] [--shared DIR] [--only evo umeyama]
"""
import json
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

# common.py (the helpers every script here shares) is in tools/golden/, one level up: put that
# folder on sys.path, so that the import works from the repository root or from any other folder.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import REPO, Fixtures, parser  # noqa: E402

FIXTURES = Fixtures("pdnav-core", "metrics")

SEQUENCE = "V1_02_medium"
SUBSAMPLE, DROP_HEAD, DROP_TAIL, JITTER_NS = 10, 5, 3, 300_000
AXIS0, ANGLE0, SCALE, T0 = (0.2, -0.3, 0.9), 0.7, 1.07, (1.5, -2.0, 0.4)
AXIS_DRIFT = (1.0, 2.0, -1.0)
MAX_DIFF = 0.001  # s, evo association


# ---------------------------------------------------------------------------------------------
# the trajectory pair (w, x, y, z quaternions, as in euroc_perturbed.rs)

def axis_angle_quat(axis, angle):
    n = math.sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2])
    s = math.sin(0.5 * angle) / n
    return (math.cos(0.5 * angle), axis[0] * s, axis[1] * s, axis[2] * s)


def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def qrot(q, v):
    w, x, y, z = q
    r = ((1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
         (2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)),
         (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)))
    return [r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2] for i in range(3)]


def drift(tau):
    return (0.30 * math.sin(0.05 * tau) + 0.004 * tau + 0.002 * math.sin(3.1 * tau),
            0.20 * (1.0 - math.cos(0.07 * tau)),
            0.10 * math.sin(0.11 * tau + 0.3))


def drift_angle(tau):
    return 0.05 * math.sin(0.09 * tau) + 0.002 * tau


def stamp(ns):
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def tum_pair(csv):
    rows = []
    for line in csv.read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        c = line.strip().split(",")
        rows.append((int(c[0]), [float(v) for v in c[1:8]]))
    rows = rows[::SUBSAMPLE]  # 200 Hz -> 20 Hz
    ts0 = rows[0][0]
    q0 = axis_angle_quat(AXIS0, ANGLE0)
    gt = est = "# t x y z qx qy qz qw\n"
    for k, (ts, v) in enumerate(rows):
        p, q = v[0:3], tuple(v[3:7])  # q = w, x, y, z
        gt += f"{stamp(ts)} {p[0]!r} {p[1]!r} {p[2]!r} {q[1]!r} {q[2]!r} {q[3]!r} {q[0]!r}\n"
        if k < DROP_HEAD or k >= len(rows) - DROP_TAIL:
            continue
        tau = (ts - ts0) / 1e9
        rp = qrot(q0, p)
        d = drift(tau)
        pe = [SCALE * rp[i] + T0[i] + d[i] for i in range(3)]
        qe = qmul(qmul(q0, q), axis_angle_quat(AXIS_DRIFT, drift_angle(tau)))
        te = ts + ((k % 3) - 1) * JITTER_NS
        est += f"{stamp(te)} {pe[0]!r} {pe[1]!r} {pe[2]!r} {qe[1]!r} {qe[2]!r} {qe[3]!r} {qe[0]!r}\n"
    return gt, est


# ---------------------------------------------------------------------------------------------
# numpy versions of the protocols (docs/PROTOCOLS.md), on synced, unaligned positions

def protocols(p_gt, p_est, t_gt):
    window = int(round(60.0 / np.median(np.diff(t_gt))))
    out = {"window_frames": window}
    for key, dims in [("2d", 2), ("3d", 3)]:
        g, e = p_gt[:, :dims], p_est[:, :dims]
        n = len(g)
        err = e - g
        delta = min(window, n - 1)
        drift_err = (e[delta:] - e[:-delta]) - (g[delta:] - g[:-delta])
        # RoNIN (source/metric.py): component RMSE; short sequences scaled (not needed here)
        assert n > window
        ronin = {"ate": float(np.sqrt(np.mean(err ** 2))), "rte": float(np.sqrt(np.mean(drift_err ** 2)))}
        euclid = {"ate": float(np.sqrt(np.mean(np.sum(err ** 2, 1)))),
                  "rte": float(np.sqrt(np.mean(np.sum(drift_err ** 2, 1))))}
        # the authors' code: three axes, z padded with 0 in 2D
        pad = lambda a: np.concatenate([a, np.zeros((len(a), 3 - dims))], 1)
        err3, drift3 = pad(err), pad(drift_err)
        dg, de = np.diff(g, axis=0), np.diff(e, axis=0)
        ng, ne = np.linalg.norm(dg, axis=1), np.linalg.norm(de, axis=1)
        prod = ng * ne
        cos = np.where(prod > 0, np.sum(dg * de, 1) / np.where(prod > 0, prod, 1.0), 0.0)
        pd_code = {"ate": float(np.sqrt(np.mean(err3 ** 2))), "rte": float(np.sqrt(np.mean(drift3 ** 2))),
                   "mcs": float(np.mean(cos)), "mcs_pooled_std": float(np.std(cos, ddof=1))}
        paper = {"ate": euclid["ate"], "rte": float(np.mean(np.linalg.norm(de - dg, axis=1))),
                 "tlr": float(np.sum(ne) / np.sum(ng)), "mcs": float(np.mean(cos))}
        out[key] = {"euclidean": euclid, "ronin": ronin, "pd_code": pd_code, "paper": paper}
    return out


# ---------------------------------------------------------------------------------------------

def make_evo(shared):
    import copy
    import evo
    from evo.core import metrics, sync
    from evo.core.metrics import PoseRelation, StatisticsType, Unit
    from evo.core.trajectory import Plane
    from evo.tools import file_interface

    csv = shared / "euroc" / SEQUENCE / "mav0" / "state_groundtruth_estimate0" / "data.csv"
    gt_text, est_text = tum_pair(csv)
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "gt.tum").write_text(gt_text)
        (Path(tmp) / "est.tum").write_text(est_text)
        ref = file_interface.read_tum_trajectory_file(str(Path(tmp) / "gt.tum"))
        est = file_interface.read_tum_trajectory_file(str(Path(tmp) / "est.tum"))
    ref, est = sync.associate_trajectories(ref, est, max_diff=MAX_DIFF)

    def ape(r, e, relation):
        m = metrics.APE(relation)
        m.process_data((r, e))
        return float(m.get_statistic(StatisticsType.rmse))

    def rpe(r, e, relation, delta, all_pairs=False):
        m = metrics.RPE(relation, delta=delta, delta_unit=Unit.frames, all_pairs=all_pairs)
        m.process_data((r, e))
        return float(m.get_statistic(StatisticsType.rmse))

    def aligned(kind):
        e = copy.deepcopy(est)
        scale = 1.0
        if kind == "se3":
            e.align(ref)
        elif kind == "sim3":
            _, _, scale = e.align(ref, correct_scale=True)
        elif kind == "origin":
            e.align_origin(ref)
        return e, scale

    def projected(traj):
        t = copy.deepcopy(traj)
        t.project(Plane.XY)
        return t

    T, R = PoseRelation.translation_part, PoseRelation.rotation_angle_rad
    out = {"evo_version": evo.__version__, "sequence": SEQUENCE, "subsample": SUBSAMPLE,
           "matched_poses": int(ref.num_poses)}
    ests = {k: aligned(k) for k in ["none", "se3", "sim3", "origin"]}
    out["sim3_scale"] = float(ests["sim3"][1])
    out["ape_m"] = {k: ape(ref, e, T) for k, (e, _) in ests.items()}
    out["ape_rad"] = {k: ape(ref, e, R) for k, (e, _) in ests.items()}
    ref_xy = projected(ref)
    out["ape_m_xy"] = {k: ape(ref_xy, projected(ests[k][0]), T) for k in ["none", "se3"]}
    out["ape_rad_xy"] = {"se3": ape(ref_xy, projected(ests["se3"][0]), R)}
    e0 = ests["none"][0]
    out["rpe_m"] = {"1": rpe(ref, e0, T, 1), "10": rpe(ref, e0, T, 10),
                    "10_all_pairs": rpe(ref, e0, T, 10, True),
                    "10_sim3": rpe(ref, ests["sim3"][0], T, 10),
                    "10_xy": rpe(ref_xy, projected(e0), T, 10)}
    out["rpe_rad"] = {"1": rpe(ref, e0, R, 1), "10": rpe(ref, e0, R, 10),
                      "10_all_pairs": rpe(ref, e0, R, 10, True)}
    out["numpy_protocols_unaligned"] = protocols(ref.positions_xyz, est.positions_xyz, ref.timestamps)
    return json.dumps(out, indent=1)


def make_umeyama():
    from evo.core.geometry import umeyama_alignment

    gt = np.array([[0.0, 0.0, 0.0], [1.0, 0.2, 0.1], [0.3, 2.0, -0.4],
                   [-0.5, 0.7, 1.5], [1.2, -1.1, 0.6], [-0.8, -0.4, -0.9]])
    c, s = math.cos(0.4), math.sin(0.4)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    mirror = np.diag([1.0, 1.0, -1.0])
    est = (rz @ (mirror @ gt.T)).T + np.array([0.3, -0.2, 0.5])
    out = {"gt": gt.tolist(), "est": est.tolist()}
    for key, with_scale in [("se3", False), ("sim3", True)]:
        r, t, scale = umeyama_alignment(est.T, gt.T, with_scale)
        res = gt - (scale * (r @ est.T).T + t)
        out[key] = {"rotation": r.tolist(), "translation": t.tolist(), "scale": float(scale),
                    "rmse": float(np.sqrt(np.mean(np.sum(res ** 2, 1))))}
    return json.dumps(out, indent=1)


def default_shared():
    """Like pdnav_core::io::shared_data: $PDNAV_SHARED_DATA, else shared/data in an ancestor."""
    env = os.environ.get("PDNAV_SHARED_DATA")
    if env:
        return Path(env)
    for anc in [REPO, *REPO.parents]:
        if (anc / "shared" / "data").is_dir():
            return anc / "shared" / "data"
    sys.exit("EuRoC data not found: set PDNAV_SHARED_DATA or pass --shared DIR (the folder holding euroc/)")


def main():
    p = parser(__doc__, files=True)
    p.add_argument("--shared", type=Path, default=None, help="the shared data folder (holding euroc/V1_02_medium)")
    p.add_argument("--only", nargs="+", choices=["evo", "umeyama"], default=["evo", "umeyama"])
    a = p.parse_args()
    if "evo" in a.only:
        FIXTURES.finish("evo_v1_02_medium.json", make_evo(a.shared or default_shared()), a.out, a.check)
    if "umeyama" in a.only:
        FIXTURES.finish("umeyama_reflection.json", make_umeyama(), a.out, a.check)


if __name__ == "__main__":
    sys.exit(main())
