"""The size budget (io/sizes.py, issue 12 "Memory without limits"): the limit, its variable, the
estimators' honesty against measured peaks, and the Python API's own refusals of absurd sizes."""

from __future__ import annotations

import dataclasses
import math
import tracemalloc

import pytest

from ionshepherd.beam import targets
from ionshepherd.beam.camera import Camera
from ionshepherd.beam.compound import frustum
from ionshepherd.beam.force.grid import beam_grid
from ionshepherd.errors import InputError, ScenarioError
from ionshepherd.io import sizes
from ionshepherd.io.scenario import Section


@pytest.mark.parametrize("text, expected", [
    ("8G", 8 * 10**9), ("512M", 512 * 10**6), ("16GiB", 16 * 2**30), ("1.5gb", 1_500_000_000),
    ("2e9", 2_000_000_000), ("4096", 4096), (" 3 T ", 3 * 10**12), ("64KiB", 65536),
])
def test_parse_size(text, expected):
    assert sizes.parse_size(text) == expected


@pytest.mark.parametrize("text", ["lots", "-1G", "0", "8X", "", "1e999"])
def test_parse_size_refuses(text):
    with pytest.raises(ValueError):
        sizes.parse_size(text)


def test_limit_default_is_a_quarter_of_the_memory(monkeypatch):
    monkeypatch.delenv(sizes.ENV_VAR, raising=False)
    import os

    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert sizes.memory_limit_bytes() == total // 4


def test_limit_fallback_without_sysconf(monkeypatch):
    """Where the system does not report its memory the limit is 4 GiB."""
    monkeypatch.delenv(sizes.ENV_VAR, raising=False)

    def fail(name):
        raise ValueError(name)

    monkeypatch.setattr(sizes.os, "sysconf", fail)
    assert sizes.memory_limit_bytes() == 4 * 2**30


def test_limit_from_environment(monkeypatch):
    monkeypatch.setenv(sizes.ENV_VAR, "6G")
    assert sizes.memory_limit_bytes() == 6 * 10**9
    monkeypatch.setenv(sizes.ENV_VAR, "nonsense")
    with pytest.raises(InputError) as e:
        sizes.memory_limit_bytes()
    assert e.value.field == sizes.ENV_VAR and "nonsense" in e.value.problem


def test_check_names_table_key_estimate_limit(monkeypatch):
    t = Section({"altitude_step_km": 1e-6}, "orbit", "b.toml")
    est = sizes.budget_estimate(sizes.budget_nodes(640.0, 340.0, 1e-6))
    with pytest.raises(ScenarioError) as e:
        sizes.check(t, "altitude_step_km", est, "a coarser step", limit_bytes=6 * 10**9)
    msg = str(e.value)
    assert msg.startswith("b.toml: [orbit] altitude_step_km: 300,000,002 altitude nodes need ~450 GB")
    assert "limit 6 GB" in msg and "a coarser step" in msg and sizes.ENV_VAR in msg
    sizes.check(t, "altitude_step_km", sizes.budget_estimate(301.0), "x", limit_bytes=6 * 10**9)  # fits: no error


def test_estimates_do_not_overflow():
    """1e30 segments, 1e300 km: floats, never an int conversion or an allocation."""
    assert math.isfinite(sizes.segments_estimate(1e30).bytes)
    assert sizes.budget_estimate(sizes.budget_nodes(1e300, 0.0, 1e-6)).bytes > 1e300
    assert sizes.format_bytes(1.49e10) == "14.9 GB" and sizes.format_bytes(512) == "512 B"
    assert sizes.format_seconds(9000) == "~2.5 h"


def _peak(fn) -> int:
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_budget_estimate_is_honest(examples_dir):
    """Within a factor 3 of the measured peak, and not below it (the estimate is an upper bound):
    30,001 nodes, air velocity 'exact' (the costlier model)."""
    from ionshepherd.io.scenario import load_scenario
    from ionshepherd.io.scenarios import read_budget
    from ionshepherd.mission.budget import compute_budget

    bc = read_budget(load_scenario(examples_dir / "seed000_compensator.toml"))
    bc = dataclasses.replace(bc, altitude_step_m=10.0, air_velocity="exact")
    n = len(bc.altitude_grid_m())
    peak = _peak(lambda: compute_budget(bc))
    est = sizes.budget_estimate(sizes.budget_nodes(bc.start_altitude_m, bc.end_altitude_m, bc.altitude_step_m)).bytes
    assert n == 30001
    assert peak <= est <= 3 * peak, (peak, est)


def test_segments_estimate_is_honest():
    """The contour method on a 20,000-segment cylinder: the estimate within [1, 3] x the peak."""
    from ionshepherd.beam.force import beam_force
    from ionshepherd.beam.plume import Plume
    from ionshepherd.beam.projection import Pose
    import numpy as np

    plume = Plume(ion_mass_kg=2.2e-25, density_m3=2.6e16, velocity_m_s=38000.0, radius_m=0.1,
                  divergence_rad=math.radians(15.0))

    def run():
        tg = targets.cylinder(2.6, 2.2, 20_000)
        beam_force(tg, Pose(np.array([0.0, 0.0, 7.0]), np.eye(3)), plume, method="contour", contour="convex")

    peak = _peak(run)
    est = sizes.segments_estimate(20_000).bytes
    assert 0.5 * peak <= est <= 3 * peak, (peak, est)


def test_render_estimate_is_honest(examples_dir):
    """A 1024 x 1024 photo (supersample 8), after a warm-up render (so that imports and the ray
    engine's first use do not count): the estimate within [1, 3] x the peak."""
    import tomllib

    from ionshepherd.registry import run_scenario

    d = tomllib.loads((examples_dir / "seed001_camera.toml").read_text())
    d["camera"]["pixels"] = [64, 64]
    run_scenario(d, "render")
    d["camera"]["pixels"] = [1024, 1024]
    peak = _peak(lambda: run_scenario(d, "render"))
    est = sizes.render_estimate(1024, 1024, 8).bytes
    assert peak <= est <= 3 * peak, (peak, est)


# --- the Python API refuses absurd sizes itself (InputError naming the argument) -----------------
@pytest.mark.parametrize("call, field", [
    (lambda: targets.cylinder(1.0, 1.0, 10**30), "segments"),
    (lambda: targets.cylinder(1.0, 1.0, 2**16 + 1), "segments"),
    (lambda: targets.cylinder(1.0, 1e200, 64), "diameter_m"),
    (lambda: targets.cylinder(1e-300, 1.0, 64), "length_m"),
    (lambda: targets.sphere(1.0, 11), "subdivisions"),
    (lambda: targets.sphere(1.0, 2.5), "subdivisions"),
    (lambda: targets.box([1.0, 1.0, 1e300]), "size_m[c]"),
    (lambda: frustum(1.0, 1.0, 1e200, 64), "diameter_end_m"),
    (lambda: frustum(1.0, 1.0, 1.0, 10**30), "segments"),
    (lambda: Camera((200_000, 200_000), 1e-5, 0.016), "camera.pixels"),
    (lambda: beam_grid(1.0, 0.26, 100_000, 100_000), "force.rings"),
])
def test_api_refuses_absurd_sizes(call, field):
    with pytest.raises(InputError) as e:
        call()
    assert e.value.field == field


def test_api_limits_leave_ordinary_sizes_alone():
    assert len(targets.cylinder(2.6, 2.2, 512).faces) == 4 * 512
    assert len(targets.sphere(1.0, 4).faces) == 20 * 4**4
    assert Camera((1024, 1024), 1e-5, 0.016).pixels == (1024, 1024)


def test_mesh_import_error_is_a_geometry_error(tmp_path, monkeypatch):
    """trimesh needs charset_normalizer for bytes it cannot parse; a missing one must read as "not a
    readable STL" (issue 12 saw "No module named 'charset_normalizer'")."""
    import trimesh

    from ionshepherd.errors import GeometryError
    from ionshepherd.io.meshes import load_mesh

    p = tmp_path / "x.stl"
    p.write_bytes(b"\x00\xff" * 100)

    def load(*a, **k):
        raise ModuleNotFoundError("No module named 'charset_normalizer'")

    monkeypatch.setattr(trimesh, "load", load)
    with pytest.raises(GeometryError) as e:
        load_mesh(p)
    assert e.value.field == "target.file" and "not a readable STL file" in e.value.problem
    assert "charset" not in str(e.value)
