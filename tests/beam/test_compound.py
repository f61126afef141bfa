"""Compound targets (beam.compound) and their scenario tables.

Mass properties are checked against the closed forms of a box and a thin plate (exact for a faceted box and
plate, so 1e-12 relative) and against the parallel-axis theorem.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ionshepherd.beam import targets as T
from ionshepherd.beam.compound import Part, compound, frustum, mass_properties
from ionshepherd.beam.force import beam_force
from ionshepherd.beam.projection import Pose
from ionshepherd.errors import InputError, ScenarioError
from ionshepherd.io.scenarios.beam import read_force
from ionshepherd.io.scenario import Scenario, load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def box_inertia(m, a, b, c):
    return m / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def test_box_and_plate_mass_properties():
    mp = mass_properties(T.box([2.0, 1.0, 0.5]), density=100.0)
    assert mp.mass_kg == pytest.approx(100.0, rel=1e-12)
    assert np.allclose(mp.center_of_mass_m, 0, atol=1e-12)
    assert np.allclose(mp.inertia_kg_m2, box_inertia(100.0, 2.0, 1.0, 0.5), rtol=1e-12, atol=1e-12)
    pl = mass_properties(T.plate([2.0, 1.0]), mass_kg=6.0)  # thin shell
    assert np.allclose(pl.inertia_kg_m2, 6.0 / 12 * np.diag([1.0, 4.0, 5.0]), rtol=1e-12, atol=1e-12)


def test_compound_of_two_boxes_parallel_axes():
    a = Part(T.box([1.0, 1.0, 1.0]), position_m=[1.0, 0.0, 0.0], mass_kg=3.0)
    b = Part(T.box([1.0, 1.0, 1.0]), position_m=[-1.0, 0.0, 0.0], mass_kg=1.0)
    ct = compound([a, b])
    # combined centre of mass at x = (3 - 1)/4 = 0.5 in the design frame; the target is re-centred on it
    assert np.allclose(ct.design_to_body[1], [0.5, 0, 0])
    assert np.allclose(ct.target.vertices_m[:, 0].min(), -2.0) and np.allclose(ct.target.vertices_m[:, 0].max(), 1.0)
    I = box_inertia(4.0, 1, 1, 1) + np.diag([0.0, 1.0, 1.0]) * (3 * 0.5**2 + 1 * 1.5**2)
    assert np.allclose(ct.mass.inertia_kg_m2, I, rtol=1e-12)
    assert ct.target.closed and ct.target.meta["part_index"].tolist() == [0] * 12 + [1] * 12


def test_rotated_part_and_principal_axes():
    R = Pose.from_krylov([0, 0, 0], [0, 0, 30]).rotation
    p = Part(T.box([3.0, 1.0, 0.5]), rotation=R, mass_kg=2.0)
    ct = compound([p], principal_axes=True)
    assert np.allclose(np.sort(np.diag(ct.mass.inertia_kg_m2)), np.sort(np.diag(box_inertia(2.0, 3.0, 1.0, 0.5))))
    assert np.allclose(ct.mass.inertia_kg_m2, np.diag(np.diag(ct.mass.inertia_kg_m2)), atol=1e-12)


def test_mixed_open_and_closed_parts_flags():
    ct = compound([Part(T.box([1, 1, 1]), mass_kg=10.0),
                   Part(T.plate([1.0, 2.0]), position_m=[0, 2.0, 0], areal_density_kg_m2=2.0)])
    assert not ct.target.closed
    assert ct.target.meta["face_closed"].tolist() == [True] * 12 + [False] * 2
    assert ct.mass.mass_kg == pytest.approx(14.0)


def test_frustum_volume():
    n = 256
    fr = frustum(1.0, 0.5, 1.1, segments=n)
    k = n / (2 * np.pi) * np.sin(2 * np.pi / n)  # inscribed polygon area / circle area
    r1, r2 = 0.25, 0.55
    assert fr.volume_m3 == pytest.approx(k * np.pi / 3 * (r1 * r1 + r1 * r2 + r2 * r2), rel=1e-12)
    assert not frustum(1.0, 0.5, 1.1, closed=False).closed


def test_part_errors():
    with pytest.raises(InputError, match="exactly one"):
        Part(T.box([1, 1, 1]))
    with pytest.raises(InputError, match="open surface has no volume"):
        Part(T.plate([1, 1]), density_kg_m3=10.0)
    with pytest.raises(InputError, match="rotation"):
        Part(T.box([1, 1, 1]), rotation=np.ones((3, 3)), mass_kg=1.0)


@pytest.mark.parametrize("name", ["upper_stage.toml", "satellite_bus.toml"])
def test_examples_load_and_agree(name):
    sc = read_force(load_scenario(EXAMPLES / name))
    assert sc.target.meta["shape"] == "compound"
    pose = sc.poses()[0]
    s = beam_force(sc.target, pose, sc.plume, method="surface")
    c = beam_force(sc.target, pose, sc.plume, method="contour", contour="silhouette")
    assert np.allclose(s.force_N, c.force_N, rtol=1e-9, atol=1e-15)


def _scenario(parts):
    return Scenario({"target": {"shape": "compound", "parts": parts}})


def test_scenario_errors_name_the_key():
    from ionshepherd.io.scenarios.beam import target_from_table

    with pytest.raises(ScenarioError, match=r"parts\[0\].*mass_kg"):
        target_from_table(_scenario([{"shape": "box", "size_m": [1, 1, 1]}]).table("target"))
    with pytest.raises(ScenarioError, match="size_m"):
        target_from_table(_scenario([{"shape": "box", "mass_kg": 1.0}]).table("target"))
    with pytest.raises(ScenarioError, match="open surface"):
        target_from_table(_scenario([{"shape": "plate", "size_m": [1, 1], "density_kg_m3": 3.0}]).table("target"))
    with pytest.raises(ScenarioError, match="compound"):
        target_from_table(Scenario({"target": {"shape": "compound", "parts": [], "size_m": [1, 1, 1]}}).table("target"))


def test_overlapping_density_parts_double_count_and_warn():
    import warnings

    from ionshepherd.beam.compound import OverlapDensityWarning

    box = T.box([1.0, 1.0, 1.0])
    with pytest.warns(OverlapDensityWarning, match="counted once per part"):
        ct = compound([Part(box, density_kg_m3=1000.0), Part(box, position_m=[0.5, 0, 0], density_kg_m3=1000.0)])
    assert ct.mass.mass_kg == pytest.approx(2000.0, rel=1e-12)  # documented: the 0.5 m^3 overlap counts twice
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        compound([Part(box, density_kg_m3=1000.0), Part(box, position_m=[1.0, 0, 0], density_kg_m3=1000.0)])  # touch
        compound([Part(box, mass_kg=1000.0), Part(box, position_m=[0.5, 0, 0], mass_kg=500.0)])  # masses given
