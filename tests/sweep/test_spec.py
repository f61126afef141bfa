"""The sweep file: its errors name the field; [scenario] overrides are checked (issue 8)."""

from __future__ import annotations

import pytest

from ionshepherd.errors import ScenarioError

from .helpers import _sweep


def test_sweep_file_errors_name_the_field():
    with pytest.raises(ScenarioError, match=r"parameter\[0\].*krylov_deg"):
        _sweep([{"key": "pose.krylow_deg[1]", "values": [1.0]}])
    with pytest.raises(ScenarioError, match="no table"):
        _sweep([{"key": "orbit.inclination_deg", "values": [1.0]}])
    with pytest.raises(ScenarioError, match="exactly one of values"):
        _sweep([{"key": "beam.divergence_deg", "values": [1.0], "distribution": "normal", "mean": 1, "std": 1}])
    with pytest.raises(ScenarioError, match="zip"):
        _sweep([{"key": "beam.divergence_deg", "values": [1.0, 2.0]}, {"key": "beam.mach", "values": [30.0]}],
               combine="zip")
    with pytest.raises(ScenarioError, match="seed"):
        _sweep([{"key": "beam.divergence_deg", "distribution": "uniform", "low": 10, "high": 20}], samples=4)
    with pytest.raises(ScenarioError, match="no such element"):
        _sweep([{"key": "pose.krylov_deg[3]", "values": [1.0]}])
    with pytest.raises(ScenarioError, match=r"\[sweep\] command"):
        _sweep([], command="forse")
    with pytest.raises(ScenarioError, match="not an argument"):
        _sweep([{"key": "beam.mach", "distribution": "normal", "mean": 50, "std": 1, "low": 3}], samples=2, seed=1)


def test_scenario_overrides_are_checked():
    with pytest.raises(ScenarioError, match=r"\[scenario.target\] segmnts.*segments"):
        _sweep([], overrides={"target": {"segmnts": 64}})
    with pytest.raises(ScenarioError, match=r"\[scenario.beem\].*\[scenario.beam\]"):
        _sweep([], overrides={"beem": {"mach": 30}})
    sw = _sweep([], overrides={"target": {"segments": 64}})
    assert sw.n_cases == 1 and sw.base["target"]["segments"] == 64 and sw.base["target"]["length_m"] == 2.6
