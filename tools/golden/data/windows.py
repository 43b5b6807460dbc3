#!/usr/bin/env python3
"""Golden divisors for pdnav-data's Standardization::from_windows
(crates/pdnav-data/tests/fixtures/windows/standardization.json).

The *expected* values: for each modality (accel, gyro of ``x``; velocity, angular velocity of
``y``), the population standard deviation across the 12 windows of every real and imaginary STFT
value of its 3 channels (3 x 16 x 8 x 2 features), the largest of them, times 5;
``per_axis_max_std`` the largest per channel (unscaled). STFT: ``torch.stft`` (torch 2.15.0) in
float64 on the float32 data, n_fft 30, hop 14, periodic Hann(30), center, constant padding,
one-sided, not normalised; cross-checked against a plain numpy 2.4.6 STFT.

The *input windows* cannot be regenerated: the README says only "sines and Gaussian noise from
numpy's default_rng(20240611)", not which sines or in which order they were drawn. This script
therefore reads ``x`` and ``y`` from the committed fixture (or from ``--inputs FILE`` with the same
two keys) and recomputes everything else from them.

Usage: python3 tools/golden/data/windows.py [--out DIR] [--check] [--inputs FILE] [--numpy-oracle]
"""
import json
import sys
from pathlib import Path

import numpy as np

# common.py (the helpers every script here shares) is in tools/golden/, one level up: put that
# folder on sys.path, so that the import works from the repository root or from any other folder.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import Fixtures, parser  # noqa: E402

FIXTURES = Fixtures("pdnav-data", "windows")
SCALING = 5.0


# ---------------------------------------------------------------------------------------------

def hann():
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(30) / 30)


def stft_numpy(v):
    """(..., 100) -> (..., 16, 8, 2): zero padding 15, periodic Hann, rfft."""
    xp = np.pad(v, [(0, 0)] * (v.ndim - 1) + [(15, 15)])
    fr = np.stack([xp[..., 14 * i:14 * i + 30] * hann() for i in range(8)], -2)
    s = np.swapaxes(np.fft.rfft(fr, axis=-1), -1, -2)
    return np.stack([s.real, s.imag], -1)


def stft_torch(v):
    import torch

    t = torch.tensor(v, dtype=torch.float64)
    lead = t.shape[:-1]
    s = torch.stft(t.reshape(-1, t.shape[-1]), n_fft=30, hop_length=14, win_length=30,
                   window=torch.hann_window(30, periodic=True, dtype=torch.float64), center=True,
                   pad_mode="constant", normalized=False, onesided=True, return_complex=True)
    return torch.view_as_real(s).reshape(*lead, 16, 8, 2).numpy()


def shortest_f32(a):
    """float32 values as the shortest decimal that reads back to the same float32."""
    return [[[float(str(np.float32(v))) for v in ch] for ch in w] for w in a]


def make(inputs, numpy_oracle):
    src = json.loads(Path(inputs).read_text())
    x = np.array(src["x"], dtype=np.float32).astype(np.float64)  # (12, 6, 100)
    y = np.array(src["y"], dtype=np.float32).astype(np.float64)
    expected, per_axis = {}, {}
    for name, arr, chans in [("acc", x, slice(0, 3)), ("gyro", x, slice(3, 6)),
                             ("vel", y, slice(0, 3)), ("ang_vel", y, slice(3, 6))]:
        ref = stft_numpy(arr[:, chans, :])
        spec = ref if numpy_oracle else stft_torch(arr[:, chans, :])
        assert np.abs(spec - ref).max() <= 1e-9 * np.abs(ref).max(), name
        std = spec.std(axis=0)  # population std across the windows, per feature
        per_axis[name] = std.reshape(3, -1).max(axis=1).tolist()
        expected[name] = float(SCALING * std.max())
    out = {"description": "see README.md", "windows": int(x.shape[0]), "length": int(x.shape[2]),
           "scaling": SCALING, "x": shortest_f32(x), "y": shortest_f32(y),
           "expected": expected, "per_axis_max_std": per_axis}
    return json.dumps(out)


def main():
    p = parser(__doc__)
    p.add_argument("--inputs", help="JSON with x and y (default: the committed fixture)")
    p.add_argument("--numpy-oracle", action="store_true", help="numpy STFT instead of torch.stft")
    a = p.parse_args()
    inputs = a.inputs or FIXTURES.dir() / "standardization.json"
    FIXTURES.finish("standardization.json", make(inputs, a.numpy_oracle), a.out, a.check)


if __name__ == "__main__":
    sys.exit(main())
