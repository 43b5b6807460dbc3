#!/usr/bin/env python3
"""STFT / iSTFT goldens for pdnav-model's spectra module
(crates/pdnav-model/tests/fixtures/spectra/stft_golden.json).

numpy 2.4.6 in float64 computes the STFT of a seeded signal batch and the iSTFT of a random
spectrum batch (n_fft 30, win 30, hop 14, periodic Hann, 15 zeros each side, one-sided, not
normalised, inverse length 100); torch 2.15.0 (``torch.stft``/``torch.istft``, float64) cross-checks
them and gives the autograd gradient of ``sum(istft(any_spectrum) * weights)``. Without torch,
``--numpy-oracle`` takes that gradient from the adjoint of the (linear) numpy iSTFT instead
(agrees with torch to ~3e-16) and skips the cross-check.

Usage: python3 tools/golden/model/spectra.py [--out DIR] [--check] [--numpy-oracle]
"""
import json
import sys
from pathlib import Path

import numpy as np

# common.py (the helpers every script here shares) is in tools/golden/, one level up: put that
# folder on sys.path, so that the import works from the repository root or from any other folder.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import Fixtures, f32, parser  # noqa: E402

FIXTURES = Fixtures("pdnav-model", "spectra")
SEED = 20240611
DESCRIPTION = ("STFT n_fft=30 hop=14 periodic Hann(30), 15 zeros padded each side, onesided, not "
               "normalised; layout signal (B,C,100), spectrum (B,C,16 bins,8 frames,2=[re,im]); numpy float64")


# ---------------------------------------------------------------------------------------------

def hann():
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(30) / 30)


def stft(x):
    """(..., 100) -> (..., 16 bins, 8 frames, 2)."""
    xp = np.pad(x, [(0, 0)] * (x.ndim - 1) + [(15, 15)])
    fr = np.stack([xp[..., 14 * i:14 * i + 30] * hann() for i in range(8)], -2)
    s = np.swapaxes(np.fft.rfft(fr, axis=-1), -1, -2)
    return np.stack([s.real, s.imag], -1)


def istft(ri, length=100):
    """(..., 16, 8, 2) -> (..., length): irfft (imaginary DC/Nyquist ignored) * w, overlap-add at
    hop 14, divided by the summed w², samples 15..15+length."""
    w = hann()
    s = ri[..., 0] + 1j * ri[..., 1]
    fr = np.fft.irfft(np.swapaxes(s, -1, -2), n=30, axis=-1) * w
    total = 30 + 14 * 7
    y = np.zeros(ri.shape[:-3] + (total,))
    env = np.zeros(total)
    for i in range(8):
        y[..., 14 * i:14 * i + 30] += fr[..., i, :]
        env[14 * i:14 * i + 30] += w * w
    return y[..., 15:15 + length] / env[15:15 + length]


def inputs():
    rng = np.random.default_rng(SEED)
    t = np.arange(100) / 100
    signal = np.zeros((2, 6, 100))
    for b in range(2):
        for c in range(6):
            freq = rng.uniform(0.5, 12.0)
            phase = rng.uniform(0.0, 2 * np.pi)
            amp = rng.uniform(0.3, 1.0)
            noise = 0.3 * rng.standard_normal(100)
            offset = rng.uniform(-0.5, 0.5)
            signal[b, c] = amp * np.sin(2 * np.pi * freq * t + phase) + noise + offset
    any_spectrum = rng.standard_normal((2, 6, 16, 8, 2))
    weights = rng.standard_normal((2, 6, 100))
    return f32(signal), f32(any_spectrum), f32(weights)


def torch_side(signal, any_spectrum, weights, spectrum, inverse):
    import torch

    kw = dict(n_fft=30, hop_length=14, win_length=30, window=torch.hann_window(30, dtype=torch.float64),
              center=True, normalized=False, onesided=True)
    s = torch.stft(torch.tensor(signal).reshape(12, 100), pad_mode="constant", return_complex=True, **kw)
    d_stft = np.abs(torch.view_as_real(s).reshape(2, 6, 16, 8, 2).numpy() - spectrum).max()
    ri = torch.tensor(any_spectrum, requires_grad=True)
    y = torch.istft(torch.view_as_complex(ri.reshape(12, 16, 8, 2).contiguous()), length=100, **kw)
    d_istft = np.abs(y.detach().numpy().reshape(2, 6, 100) - inverse).max()
    (y.reshape(2, 6, 100) * torch.tensor(weights)).sum().backward()
    print(f"torch cross-check: STFT max |difference| {d_stft:.1e}, iSTFT {d_istft:.1e}")
    assert d_stft < 1e-12 and d_istft < 1e-12
    return ri.grad.numpy()


def numpy_gradient(weights):
    basis = istft(np.eye(256).reshape(256, 16, 8, 2))  # (256, 100): column k = istft of e_k
    return np.einsum("kn,bcn->bck", basis, weights).reshape(2, 6, 16, 8, 2)


def make(numpy_oracle):
    signal, any_spectrum, weights = inputs()
    spectrum = stft(signal)
    inverse = istft(any_spectrum)
    grad = numpy_gradient(weights) if numpy_oracle else torch_side(signal, any_spectrum, weights, spectrum, inverse)
    out = {"description": DESCRIPTION, "shape_signal": [2, 6, 100], "shape_spectrum": [2, 6, 16, 8, 2],
           "signal": signal.ravel().tolist(), "spectrum": spectrum.ravel().tolist(),
           "any_spectrum": any_spectrum.ravel().tolist(), "istft_of_any_spectrum": inverse.ravel().tolist(),
           "weights": weights.ravel().tolist(), "grad_of_weighted_istft": grad.ravel().tolist()}
    return json.dumps(out)


def main():
    p = parser(__doc__)
    p.add_argument("--numpy-oracle", action="store_true", help="no torch: gradient from the numpy adjoint")
    a = p.parse_args()
    FIXTURES.finish("stft_golden.json", make(a.numpy_oracle), a.out, a.check)


if __name__ == "__main__":
    sys.exit(main())
