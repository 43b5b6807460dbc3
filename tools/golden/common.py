"""Helpers shared by the golden-fixture generators under tools/golden/ (not a script itself).

Every generator imports this module after putting tools/golden/ on ``sys.path``. It provides:

* ``REPO``: the repository root;
* ``parser(doc, files)``: the command line every script has (``--out DIR``, ``--check``), to which a
  script adds its own options;
* ``Fixtures(crate, family)``: the fixture folder the tests read, and ``finish`` /
  ``finish_tensors``, which write a generated file there (or to ``--out``) or, with ``--check``,
  compare it with the committed one;
* ``max_diff``: the largest absolute difference between two JSON values;
* ``f32``: rounding through float32.

It needs numpy only; safetensors is imported when ``finish_tensors`` runs.
"""
import argparse
import json
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]


def parser(doc, files=False):
    """The shared options; ``files`` says whether the script writes several files (help text)."""
    p = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", help="write here instead of the fixture folder")
    p.add_argument("--check", action="store_true",
                   help=f"compare with the committed {'files' if files else 'file'}, write nothing")
    return p


class Fixtures:
    """One fixture family: crates/<crate>/tests/**/fixtures/<family>/."""

    def __init__(self, crate, family):
        self.crate, self.family = crate, family

    def dir(self):
        """The fixture folder the tests read (found wherever tests/ has been reorganised)."""
        found = sorted(REPO.glob(f"crates/{self.crate}/tests/**/fixtures/{self.family}"))
        return found[0] if found else REPO / "crates" / self.crate / "tests" / "fixtures" / self.family

    def finish(self, name, text, out_dir, check):
        """Write the JSON text ``name``, or with ``check`` compare it with the committed file."""
        target = self.dir() / name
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

    def finish_tensors(self, name, tensors, out_dir, check, metadata=None):
        """The same for a .safetensors file of torch tensors (``metadata`` goes into its header)."""
        from safetensors.torch import load_file, save_file

        target = self.dir() / name
        if check:
            committed = load_file(str(target))
            if set(committed) != set(tensors):
                print(f"{name}: tensor names differ from the committed file")
                return
            worst = max(float((committed[k].double() - tensors[k].double()).abs().max()) for k in tensors)
            print(f"{name}: max |difference| from the committed tensors {worst:.3e}")
            return
        path = Path(out_dir) / name if out_dir else target
        path.parent.mkdir(parents=True, exist_ok=True)
        save_file(tensors, str(path), metadata=metadata)
        print(f"wrote {path}")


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


def f32(a):
    """Round to float32 and widen back (the Rust API takes f32)."""
    return np.asarray(a, dtype=np.float32).astype(np.float64)
