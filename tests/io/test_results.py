"""``ionshepherd.io.results.finite_json`` and the checkpoints of ``ionshepherd.io.checkpoint``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ionshepherd.errors import ScenarioError
from ionshepherd.io.checkpoint import check_checkpoint_target, read_checkpoint, scenario_hash
from ionshepherd.io.results import finite_json
from ionshepherd.io.scenario import Scenario


def test_finite_json():
    obj = {"a": math.nan, "b": [1.0, math.inf, -math.inf], "c": (np.float64(2.5), np.int64(3), np.bool_(True)),
           "d": np.array([[1.0, np.nan]]), "e": "text", "f": None, "g": {"h": np.float32(0.5)}}
    out = finite_json(obj)
    assert out == {"a": None, "b": [1.0, None, None], "c": [2.5, 3, True], "d": [[1.0, None]], "e": "text",
                   "f": None, "g": {"h": 0.5}}
    assert type(out["c"][1]) is int and type(out["c"][2]) is bool
    json.dumps(out, allow_nan=False)  # plain JSON
    assert finite_json(out) == out


def test_scenario_hash_and_checkpoint_targets(tmp_path):
    sc = Scenario({"orbit": {"start_altitude_km": 640.0}}, "a.toml")
    assert scenario_hash(sc, "averaged") != scenario_hash(sc, "resolved")
    assert scenario_hash(sc, "averaged") == scenario_hash(Scenario(dict(sc.data), "b.toml"), "averaged")
    other = tmp_path / "notes.txt"
    other.write_text("not a checkpoint")
    with pytest.raises(ScenarioError, match="exists and is not a checkpoint"):
        check_checkpoint_target(other, scenario_hash(sc, "averaged"))
    with pytest.raises(ScenarioError, match="never replaced"):  # issue 12: not a checkpoint, --overwrite or not
        check_checkpoint_target(other, "x", overwrite=True)
    check_checkpoint_target(tmp_path / "new.npz", "x")
    with pytest.raises(ScenarioError, match="--resume.*not found"):
        read_checkpoint(tmp_path / "missing.npz", "x")
