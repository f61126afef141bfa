"""The scenario readers (``ionshepherd.io.scenarios``): one reader per command, the keys in one place."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ionshepherd.errors import ScenarioError
from ionshepherd.io.scenario import Scenario, load_scenario
from ionshepherd.io.scenarios import (CameraCase, ForceCase, ImageForceCase, RenderCase, read_budget, read_camera,
                                      read_campaign, read_force, read_image_force, read_render, read_simulation)
from ionshepherd.io.scenarios import tables
from tests.commands.test_campaign_cli import _bus

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_camera_example_parses():
    s = load_scenario(EXAMPLES / "seed001_camera.toml")
    r = read_render(s)
    assert isinstance(r, RenderCase)
    assert r.camera.camera.pixels == (1024, 1024) and np.allclose(r.camera.camera.offset_m, [0, 0.2, 0])
    f = read_image_force(s)
    assert isinstance(f, ImageForceCase)
    assert f.camera.z0_m == 7.0 and f.projection_distance_m == 0.2
    c = read_camera(s)
    assert isinstance(c, CameraCase) and c.render.pose.position_m.tolist() == r.pose.position_m.tolist()
    assert c.image_force.camera.z0_m == 7.0 and c.source == str(EXAMPLES / "seed001_camera.toml")
    assert len(repr(c)) < 200


def test_force_case():
    fc = read_force(load_scenario(EXAMPLES / "seed001_cylinder.toml"))
    assert isinstance(fc, ForceCase) and not fc.is_batch and len(fc.poses()) == 1
    assert repr(fc) == "ForceCase('cylinder', 1 pose(s), method 'contour', contour 'convex')"


def test_compound_target_gives_the_debris_mass_and_inertia(tmp_path):
    # inertia from the parts (the merged mesh of a box and two plates is open: no uniform-solid inertia)
    cs = read_campaign(load_scenario(_bus(tmp_path)))
    I = cs.case.inertia_kg_m2
    assert I.shape == (3, 3) and np.all(np.linalg.eigvalsh(I) > 0)
    # box 1450 kg (2.2 x 1.8 x 1.8 m) alone: Ixx = 1450 (1.8^2 + 1.8^2) / 12 = 783 kg m^2; the wings at
    # 3.4 m add about 32 kg x 3.4^2 = 370 kg m^2 about x
    assert I[0, 0] == pytest.approx(783.0 + 32 * 3.4**2 + 2 * 16 * 4.0**2 / 12, rel=0.05)
    # [debris] mass_kg omitted: the parts' 1482 kg
    cs = read_campaign(load_scenario(_bus(tmp_path, debris_mass="")))
    assert cs.case.budget.debris.mass_kg == pytest.approx(1482.0)
    # a mismatch above 1 % is refused
    with pytest.raises(ScenarioError, match=r"\[debris\] mass_kg.*1482"):
        read_campaign(load_scenario(_bus(tmp_path, debris_mass="mass_kg = 1575.0\n")))


def test_the_campaign_reader_does_no_heavy_work():
    from ionshepherd.beam.force.table import ForceTableSpec

    cs = read_campaign(load_scenario(EXAMPLES / "tumbling_cylinder.toml"))
    assert isinstance(cs.case.force_table, ForceTableSpec)
    assert cs.mode == "averaged" and len(cs.windows_m) == 2 and "2 window(s)" in repr(cs)


def test_simulation_and_budget_read_the_same_budget_tables():
    sc = load_scenario(EXAMPLES / "seed000_relative.toml")
    bc = read_budget(sc)
    case = read_simulation(sc)
    assert case.model.debris.mass_kg == bc.debris.mass_kg and case.model.orbit.mu_m3_s2 == bc.constants.mu_m3_s2
    assert "controller 'binomial'" in repr(case)


#: One reader of each table, the table and a scenario that has it.
READERS = [
    (read_force, "beam", "seed001_cylinder.toml", tables.BEAM_KEYS),
    (read_force, "pose", "seed001_cylinder.toml", tables.POSE_KEYS),
    (read_force, "force", "seed001_cylinder.toml", tables.FORCE_KEYS),
    (read_render, "camera", "seed001_camera.toml", tables.CAMERA_KEYS),
    (read_render, "render", "seed001_camera.toml", tables.RENDER_KEYS),
    (read_budget, "orbit", "seed000_compensator.toml", tables.ORBIT_KEYS),
    (read_budget, "shepherd", "seed000_compensator.toml", tables.SHEPHERD_KEYS),
    (read_budget, "out_of_plane", "seed000_compensator.toml", tables.OUT_OF_PLANE_KEYS),
    (read_simulation, "simulation", "seed000_relative.toml", tables.SIMULATION_KEYS),
    (read_campaign, "campaign", "seed000_campaign.toml", tables.CAMPAIGN_KEYS),
]


@pytest.mark.parametrize("reader, table, name, keys", READERS, ids=[r[1] for r in READERS])
def test_every_reader_refuses_a_key_its_table_does_not_list(reader, table, name, keys):
    data = load_scenario(EXAMPLES / name).data
    key = sorted(keys)[0]
    bad = {**data, table: {**data[table], key + "x": 1.0}}
    with pytest.raises(ScenarioError, match=rf"\[{table}\] {key}x: unknown key.*did you mean '{key}'"):
        reader(Scenario(bad, "s.toml"))


def test_the_known_tables():
    assert set(tables.TABLES) == {"orbit", "atmosphere", "shepherd", "debris", "compensator", "out_of_plane"}
    for t in ("beam", "target", "pose", "force", "camera", "render", "simulation", "campaign", "sweep", *tables.TABLES):
        assert t in tables.KNOWN_TABLES
    data = load_scenario(EXAMPLES / "seed001_cylinder.toml").data
    with pytest.raises(ScenarioError, match=r"\[beem\]: unknown table.*did you mean \[beam\]"):
        read_force(Scenario({**data, "beem": {}}, "s.toml"))


# --- [beam] thrust_N, [pose] beam_direction_body, [target] name of a mesh ---------------------------------

def _force_data():
    return load_scenario(EXAMPLES / "seed001_cylinder.toml").data


def test_beam_thrust_gives_the_density():
    from ionshepherd.beam.plume import Plume

    data = _force_data()
    beam = {k: v for k, v in data["beam"].items() if k != "density_m3"}
    fc = read_force(Scenario({**data, "beam": {**beam, "thrust_N": 0.030}}, "s.toml"))
    ref = Plume.from_thrust(0.030, 2.2e-25, 38e3, 0.1, divergence_deg=15.0, mach=50.0, profile_C=6.0)
    assert fc.plume == ref and fc.plume.thrust_N == pytest.approx(0.030, rel=1e-15)
    for bad, expect in (({**beam, "thrust_N": 0.03, "density_m3": 2.6e16}, "thrust_N: give density_m3 or thrust_N, "
                                                                           "not both"),
                        (beam, "density_m3: missing")):
        with pytest.raises(ScenarioError, match=rf"\[beam\] {expect} .*density_m3 .* or thrust_N .*exactly one"):
            read_force(Scenario({**data, "beam": bad}, "s.toml"))
    with pytest.raises(ScenarioError, match=r"\[beam\] thrust_N: got -0.03"):
        read_force(Scenario({**data, "beam": {**beam, "thrust_N": -0.03}}, "s.toml"))


def test_pose_beam_direction_and_roll():
    from ionshepherd.frames import rotation_from_beam_direction

    data = _force_data()
    pose = {"position_m": [0.0, 0.0, 7.0], "beam_direction_body": [[1.0, 0.0, 0.0], [0.0, 0.0, -2.0]],
            "roll_deg": [0.0, 30.0]}
    fc = read_force(Scenario({**data, "pose": pose}, "s.toml"))
    assert fc.is_batch and len(fc.poses()) == 2
    np.testing.assert_allclose(fc.rotations[1], rotation_from_beam_direction([0, 0, -1.0], np.radians(30.0)), atol=0)
    one = read_force(Scenario({**data, "pose": {"position_m": [0, 0, 7.0], "beam_direction_body": [0, 1.0, 0]}}, "s"))
    assert not one.is_batch
    np.testing.assert_allclose(one.rotations[0] @ [0, 1.0, 0], [0, 0, 1], atol=1e-15)
    for bad, match in (
        ({**pose, "krylov_deg": [0, 0, 0]}, r"\[pose\] beam_direction_body: give one attitude, not krylov_deg and "
                                            r"beam_direction_body"),
        ({"position_m": [0, 0, 7.0], "roll_deg": 10.0}, r"\[pose\] roll_deg: applies to beam_direction_body only"),
        ({**pose, "rotation_convention": "printed"}, r"\[pose\] rotation_convention: applies to krylov_deg only"),
        ({**pose, "roll_deg": [1.0, 2.0, 3.0]}, r"\[pose\] roll_deg: 3 rolls for 2 beam directions"),
        ({**pose, "beam_direction_body": [0, 0, 0]}, r"\[pose\] beam_direction_body: has a zero vector"),
    ):
        with pytest.raises(ScenarioError, match=match):
            read_force(Scenario({**data, "pose": bad}, "s.toml"))


def test_target_name_is_honoured_for_meshes(tmp_path):
    import trimesh

    trimesh.creation.box(extents=[1.0, 2.0, 3.0]).export(tmp_path / "bus.stl")
    data = _force_data()
    tgt = {"shape": "mesh", "file": str(tmp_path / "bus.stl")}
    assert read_force(Scenario({**data, "target": tgt}, "s.toml")).target.name == "bus"  # the file's stem
    named = read_force(Scenario({**data, "target": {**tgt, "name": "SL-8 upper stage"}}, "s.toml"))
    assert named.target.name == "SL-8 upper stage" and len(named.target.faces) == 12


def test_budget_descent_rate_is_optional():
    data = load_scenario(EXAMPLES / "seed000_compensator.toml").data
    orbit = {k: v for k, v in data["orbit"].items() if k != "descent_rate_km_per_day"}
    bc = read_budget(Scenario({**data, "orbit": orbit}, "s.toml"))
    assert bc.descent_rate_m_s is None and bc.beam_efficiency == 1.0 and bc.main_isp_s == 3000.0
    assert read_budget(load_scenario(EXAMPLES / "seed000_compensator.toml")).descent_rate_m_s == pytest.approx(3e3 / 86400)


def test_budget_and_campaign_read_one_beam_efficiency_and_main_isp():
    # [shepherd] beam_efficiency / main_isp_s reach the campaign when [campaign] does not set them, and the
    # campaign's reach the budget: one value per file for both commands.
    data = load_scenario(EXAMPLES / "seed000_campaign.toml").data
    camp = {k: v for k, v in data["campaign"].items() if k not in ("beam_efficiency", "main_isp_s")}
    sh = {**data["shepherd"], "beam_efficiency": 0.8, "main_isp_s": 2500.0}
    cs = read_campaign(Scenario({**data, "shepherd": sh, "campaign": camp}, "s.toml"))
    assert cs.case.beam_efficiency == 0.8 and cs.case.main_isp_s == 2500.0
    assert cs.case.budget.beam_efficiency == 0.8
    bc = read_budget(Scenario({**data, "campaign": {**camp, "beam_efficiency": 0.7, "main_isp_s": 3100.0}}, "s"))
    assert bc.beam_efficiency == 0.7 and bc.main_isp_s == 3100.0
    with pytest.raises(ScenarioError, match=r"\[shepherd\] main_isp_s: is 2500 here but \[campaign\] main_isp_s = 3100"):
        read_budget(Scenario({**data, "shepherd": sh, "campaign": {**camp, "main_isp_s": 3100.0}}, "s.toml"))


def test_a_list_of_names_from_a_table():
    """``Section.names``: one name or a list of distinct names from the choices; anything else is one
    error naming the table, the key and the names allowed."""
    from ionshepherd.errors import ScenarioError
    from ionshepherd.io.scenario import Section

    choices = ("truth", "camera", "nominal")
    t = Section({"a": "camera", "b": ["truth", "nominal"], "c": ["truth", "truth"], "d": ["sonar"], "e": [], "f": 3},
                "estimator", "case.toml")
    assert t.names("a", choices) == ["camera"]
    assert t.names("b", choices) == ["truth", "nominal"]
    assert t.names("missing", choices, ["truth"]) == ["truth"]
    for key in "cdef":
        with pytest.raises(ScenarioError) as e:
            t.names(key, choices)
        text = str(e.value)
        assert "case.toml" in text and "[estimator]" in text and key in text and "'nominal'" in text


def test_an_inertia_must_be_a_real_bodys():
    """``Section.inertia``: principal moments or a symmetric positive-definite matrix whose principal
    moments meet the triangle inequality (I1 + I2 >= I3 holds for every mass distribution: the thin
    plate's I_z = I_x + I_y is the limit, accepted)."""
    from ionshepherd.io.scenario import Section

    t = Section({"ok": [1.0, 2.0, 3.0], "plate": [1.0, 1.0, 2.0], "rod_like": [1, 1, 100],
                 "matrix": [[2.0, 0.1, 0.0], [0.1, 2.0, 0.0], [0.0, 0.0, 3.0]],
                 "skew": [[2.0, 0.5, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]],
                 "indefinite": [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}, "tumbling", "case.toml")
    np.testing.assert_array_equal(t.inertia("ok"), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(t.inertia("plate"), [1.0, 1.0, 2.0])
    assert t.inertia("matrix").shape == (3, 3)
    for key, why in (("rod_like", "no body has"), ("skew", "not symmetric"), ("indefinite", "positive definite")):
        with pytest.raises(ScenarioError, match=why):
            t.inertia(key)
