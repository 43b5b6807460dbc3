#!/usr/bin/env python3
"""Golden numbers for pdnav-core's signal module (crates/pdnav-core/tests/fixtures/signal).

Writes three files:

* ``stft_golden.json``     torch.stft / torch.istft (float64), cross-checked against numpy
* ``resample_golden.json`` numpy.interp per component
* ``decimate_golden.json`` scipy.signal.firwin + filtfilt

Reference versions of the committed files: torch 2.15.0, numpy 2.4.6, scipy 1.17.1.
``--only resample decimate`` runs without torch; ``--numpy-oracle`` writes the numpy recipe's
STFT/iSTFT instead of torch's (it agrees with torch to < 1e-12; see tools/golden/README.md).

Usage: python3 tools/golden/core/signal.py [--out DIR] [--check] [--only NAME ...]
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

FIXTURES = Fixtures("pdnav-core", "signal")

N_FFT, HOP, WIN, PAD = 30, 14, 30, 15


# ---------------------------------------------------------------------------------------------
# STFT

def hann():
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(WIN) / WIN)  # periodic Hann(30)


def stft_numpy(x):
    """torch.stft(center=True, pad_mode='constant') spelled out: (bins, frames) complex."""
    xp = np.pad(np.asarray(x, dtype=np.float64), PAD)
    frames = 1 + (len(xp) - N_FFT) // HOP
    w = hann()
    fr = np.stack([xp[HOP * i:HOP * i + N_FFT] * w for i in range(frames)])
    return np.fft.rfft(fr, axis=1).T


def istft_numpy(spec, length):
    """Overlap-add: irfft * w summed at hop 14, divided by the summed w², samples 15..15+length."""
    w = hann()
    frames = spec.shape[1]
    fr = np.fft.irfft(spec.T, n=N_FFT, axis=1) * w
    total = N_FFT + HOP * (frames - 1)
    y, env = np.zeros(total), np.zeros(total)
    for i in range(frames):
        y[HOP * i:HOP * i + N_FFT] += fr[i]
        env[HOP * i:HOP * i + N_FFT] += w * w
    return y[PAD:PAD + length] / env[PAD:PAD + length]


def real_imag(spec):
    """(bins, frames) complex -> flat [re, im] pairs, bins-major (torch.view_as_real layout)."""
    return np.stack([spec.real, spec.imag], -1).ravel()


def stft_cases():
    """The named inputs, float32-rounded. Seeded draws are numpy default_rng."""
    n = np.arange(100)
    impulse_50, impulse_0 = np.zeros(100), np.zeros(100)
    impulse_50[50] = 1.0
    impulse_0[0] = 1.0
    cases = [(f"randn_seed{s}", np.random.default_rng(s).normal(0.0, 3.0, 100)) for s in range(3)]
    cases += [
        ("impulse_50", impulse_50),
        ("impulse_0", impulse_0),
        ("constant_2_5", np.full(100, 2.5)),
        ("sine_7hz", 1.5 * np.sin(2.0 * np.pi * 7.0 * n / 100.0 + 0.3)),
        ("randn_len57", np.random.default_rng(7).standard_normal(57)),
    ]
    return [(name, f32(x)) for name, x in cases]


def stft_batch_input():
    """6 x 100, seed 3: accel-like channels 0-2 (scale 2, offsets 0.1, -0.3, 9.81), gyro-like 3-5."""
    z = np.random.default_rng(3).standard_normal((6, 100))
    scale = np.array([2.0, 2.0, 2.0, 0.5, 0.5, 0.5])[:, None]
    offset = np.array([0.1, -0.3, 9.81, 0.0, 0.0, 0.0])[:, None]
    return f32(z * scale + offset)


def istft_inputs():
    """Random complex spectra 16 x 8 (real parts then imaginary parts), seeds 10-13."""
    out = []
    for seed, length in [(10, 100), (11, 100), (12, 90), (13, 113)]:
        rng = np.random.default_rng(seed)
        re = rng.standard_normal((16, 8))
        im = rng.standard_normal((16, 8))
        spec = f32(re) + 1j * f32(im)
        out.append((f"random_spectrum_seed{seed}_len{length}", spec, length))
    return out


def make_stft(numpy_oracle):
    if numpy_oracle:
        stft, istft, generator = stft_numpy, istft_numpy, f"numpy {np.__version__} (numpy oracle)"
    else:
        import torch

        win = torch.hann_window(WIN, dtype=torch.float64)
        kw = dict(n_fft=N_FFT, hop_length=HOP, win_length=WIN, window=win, center=True,
                  normalized=False, onesided=True)

        def stft(x):
            t = torch.tensor(np.asarray(x), dtype=torch.float64)
            return torch.stft(t, pad_mode="constant", return_complex=True, **kw).numpy()

        def istft(spec, length):
            t = torch.tensor(np.asarray(spec), dtype=torch.complex128)
            return torch.istft(t, length=length, **kw).numpy()

        generator = f"torch {torch.__version__}, numpy {np.__version__}"

    cases = []
    for name, x in stft_cases():
        s = stft(x)
        ref = stft_numpy(x)
        assert np.abs(s - ref).max() < 1e-12, name
        assert np.abs(istft(s, len(x)) - x).max() < 1e-12, name
        cases.append({"name": name, "x": x.tolist(), "bins": int(s.shape[0]),
                      "frames": int(s.shape[1]), "real_imag": real_imag(s).tolist()})
    xb = stft_batch_input()
    spectra = [real_imag(stft(xb[c])).tolist() for c in range(6)]
    batch = {"channels": 6, "samples": 100, "x": xb.ravel().tolist(), "spectra": spectra}
    inverse = []
    for name, spec, length in istft_inputs():
        y = istft(spec, length)
        assert np.abs(y - istft_numpy(spec, length)).max() < 1e-12, name
        inverse.append({"name": name, "bins": 16, "frames": 8, "real_imag": real_imag(spec).tolist(),
                        "length": length, "y": y.tolist()})
    return dump_text({"generator": generator, "stft": cases, "batch": batch, "istft": inverse})


def dump_text(obj):
    return json.dumps(obj)


# ---------------------------------------------------------------------------------------------
# resampling

def make_resample():
    rng = np.random.default_rng(20)
    t = 1000.0 + np.cumsum(rng.uniform(0.003, 0.008, 150))  # irregular steps of 3-8 ms
    noise = rng.standard_normal(150)
    x = np.stack([np.sin(2 * np.pi * 1.3 * t),
                  0.01 * t + 0.5 * np.cos(2 * np.pi * 0.7 * t),
                  noise], axis=1)
    grid = math.ceil(t[0] * 100) / 100 + np.arange(80) * 0.01  # 100 Hz grid inside the range
    assert grid[-1] < t[-1]
    t_out = np.concatenate([[t[0]], grid, [t[-1], t[40]]])  # + both end points + one input time
    y = np.stack([np.interp(t_out, t, x[:, k]) for k in range(3)], axis=1)
    return dump_text({"generator": f"numpy {np.__version__} numpy.interp", "t": t.tolist(),
                      "x": x.tolist(), "t_out": t_out.tolist(), "y": y.tolist()})


# ---------------------------------------------------------------------------------------------
# decimation

def make_decimate():
    import scipy
    import scipy.signal as ss

    cases = []
    for seed, (q, n) in zip(range(30, 34), [(2, 400), (2, 41), (3, 250), (5, 333)]):
        fs = 100.0 * q
        t = np.arange(n) / fs
        walk = np.cumsum(np.random.default_rng(seed).normal(0.0, 0.1, n))
        f_high = 0.9 * fs / 2  # 0.9 x the input Nyquist
        x = walk + np.sin(2 * np.pi * 3 * t) + 0.3 * np.sin(2 * np.pi * f_high * t)
        b = ss.firwin(20 * q + 1, 0.8 / q, window=("kaiser", 6.0))
        y = ss.filtfilt(b, [1.0], x, padtype="odd", padlen=len(b) - 1)[::q]
        cases.append({"factor": q, "taps": b.tolist(), "x": x.tolist(), "y": y.tolist()})
    gen = (f"scipy {scipy.__version__}: firwin(20*q+1, 0.8/q, window=('kaiser', 6.0)); "
           "filtfilt(b, [1], x, padtype='odd', padlen=len(b)-1)[::q]")
    return dump_text({"generator": gen, "cases": cases})


def main():
    p = parser(__doc__, files=True)
    p.add_argument("--only", nargs="+", choices=["stft", "resample", "decimate"],
                   default=["stft", "resample", "decimate"])
    p.add_argument("--numpy-oracle", action="store_true", help="STFT/iSTFT from numpy instead of torch")
    a = p.parse_args()
    makers = {"stft": ("stft_golden.json", lambda: make_stft(a.numpy_oracle)),
              "resample": ("resample_golden.json", make_resample),
              "decimate": ("decimate_golden.json", make_decimate)}
    for key in a.only:
        name, make = makers[key]
        FIXTURES.finish(name, make(), a.out, a.check)


if __name__ == "__main__":
    sys.exit(main())
