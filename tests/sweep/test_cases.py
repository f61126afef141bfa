"""The cases: grids (product, zip, ranges) and per-case random streams (issue 8)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ionshepherd import sweep as S

from .helpers import _sweep


def test_grid_product_zip_and_ranges():
    sw = _sweep([{"key": "beam.divergence_deg", "linspace": [10, 20, 3]},
                 {"key": "pose.krylov_deg[2]", "arange": [0, 90, 30]}])
    assert sw.grid_shape == (3, 3) and sw.n_cases == 9
    vals = S.case_parameters(sw, range(9))
    assert [v["beam.divergence_deg"] for v in vals] == [10.0] * 3 + [15.0] * 3 + [20.0] * 3  # first slowest
    assert [v["pose.krylov_deg[2]"] for v in vals[:3]] == [0, 30, 60]
    z = _sweep([{"key": "beam.divergence_deg", "values": [10.0, 12.0]}, {"key": "beam.mach", "values": [30.0, 40.0]}],
               combine="zip")
    assert z.n_cases == 2
    assert S.case_parameters(z, [1]) == [{"beam.divergence_deg": 12.0, "beam.mach": 40.0}]
    sc = S.case_scenario(sw, vals[5])
    assert sc["beam"]["divergence_deg"] == 15.0 and sc["pose"]["krylov_deg"] == [0.0, 45.0, 60]
    assert sw.base["pose"]["krylov_deg"] == [0.0, 45.0, 45.0]  # the base is not touched


def test_random_streams_are_per_case_and_distributed_as_asked():
    params = [{"key": "beam.divergence_deg", "distribution": "normal", "mean": 15.0, "std": 2.0},
              {"key": "pose.position_m", "distribution": "uniform", "low": [-1, -1, 0], "high": [1, 1, 0], "mode": "add"},
              {"key": "beam.density_m3", "distribution": "lognormal", "sigma": 0.1, "mode": "scale"}]
    sw = _sweep(params, samples=4000, seed=11)
    all_ = S.case_parameters(sw, range(sw.n_cases))
    assert S.case_parameters(sw, [1234]) == [all_[1234]]          # a case alone draws what it draws in the sweep
    other = _sweep(params, samples=4000, seed=12)
    assert S.case_parameters(other, [1234]) != [all_[1234]]
    d = np.array([v["beam.divergence_deg"] for v in all_])
    assert abs(d.mean() - 15.0) < 4 * 2.0 / math.sqrt(len(d)) and abs(d.std() - 2.0) < 0.1
    p = np.array([v["pose.position_m"] for v in all_])
    assert p.shape == (4000, 3) and np.all(np.abs(p[:, :2]) <= 1) and np.all(p[:, 2] == 0)
    s = np.array([v["beam.density_m3"] for v in all_])
    assert abs(np.median(np.log(s))) < 0.01 and abs(np.log(s).std() - 0.1) < 0.005
    sc = S.case_scenario(sw, all_[7])
    assert sc["pose"]["position_m"] == pytest.approx(np.add([0.0, 0.0, 7.0], all_[7]["pose.position_m"]).tolist())
    assert sc["beam"]["density_m3"] == pytest.approx(2.6e16 * all_[7]["beam.density_m3"])
