"""What the sweep tests share: inline sweeps over the example scenarios, store frames compared bit for bit."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ionshepherd import sweep as S

ROOT = Path(__file__).resolve().parents[2]
CYL = ROOT / "examples" / "seed001_cylinder.toml"
BUDGET = ROOT / "examples" / "seed000_compensator.toml"


def _sweep(params, *, command="force", base=CYL, overrides=None, **sweep_keys):
    data = {"sweep": {"command": command, "scenario": str(base), **sweep_keys}, "parameter": params}
    if overrides:
        data["scenario"] = overrides
    return S.sweep_from_dict(data, str(ROOT / "tests" / "inline_sweep.toml"))


def _attitude(n=6, **kw):
    return _sweep([{"key": "pose.krylov_deg[1]", "arange": [0, 360, 360 // n]},
                   {"key": "pose.krylov_deg[2]", "arange": [0, 180, 180 // n]}],
                  overrides={"target": {"segments": 64}}, **kw)


def _frame(store):
    df = S.SweepStore(store).read()
    return df.drop(columns=["batch_wall_s", "worker"])


def _assert_same_frames(a, b):
    assert list(a.columns) == list(b.columns)
    assert len(a) == len(b)
    for c in a.columns:
        for x, y in zip(a[c], b[c]):
            if isinstance(x, (list, np.ndarray)):
                assert np.array_equal(np.asarray(x), np.asarray(y)), c  # bit for bit
            elif isinstance(x, float) and math.isnan(x):
                assert isinstance(y, float) and math.isnan(y), c
            else:
                assert x == y, c
