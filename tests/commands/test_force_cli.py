"""``ionshepherd force`` and the scenario file format (docs/scenario.md)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from ionshepherd.cli import main

SEED = """
[beam]
ion_mass_kg = 2.2e-25
density_m3 = 2.6e16
velocity_m_s = 38000.0
radius_m = 0.1
divergence_deg = 15.0
mach = 50.0
profile_C = 6.0
projection_distance_m = 0.2

[target]
shape = "cylinder"
length_m = 2.6
diameter_m = 2.2
segments = 256

[pose]
position_m = [0.0, 0.0, 7.0]
krylov_deg = [0.0, 45.0, 45.0]
"""


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def run_json(capsys, argv):
    code = main(argv)
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


def test_example_file_reproduces_the_seed(capsys, examples_dir):
    # issue 2 "done when": the seed's example within 5 % per component (seed 001, numerical example)
    d = run_json(capsys, ["force", str(examples_dir / "seed001_cylinder.toml"), "--json"])
    np.testing.assert_allclose(d["force_N"], [-0.487e-4, 0.689e-4, 0.07], rtol=0.05)
    assert d["method"] == "contour" and len(d["torque_Nm"]) == 3


def test_grid_override_and_plot(capsys, tmp_path):
    plot = tmp_path / "fig.png"
    d = run_json(capsys, ["force", write(tmp_path, SEED), "--method", "grid", "--json", "--plot", str(plot)])
    assert d["method"] == "grid"
    assert plot.stat().st_size > 10_000
    # an existing plot is not overwritten without --overwrite
    assert main(["force", write(tmp_path, SEED), "--plot", str(plot)]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["force", write(tmp_path, SEED), "--plot", str(plot), "--overwrite"]) == 0


def test_batch_of_poses(capsys, tmp_path):
    text = SEED.replace("position_m = [0.0, 0.0, 7.0]", "position_m = [[0.0, 0.0, 7.0], [0.0, 0.0, 9.0], [0.3, 0, 8]]")
    d = run_json(capsys, ["force", write(tmp_path, text), "--json"])
    assert len(d["force_N"]) == 3
    single = run_json(capsys, ["force", write(tmp_path, SEED, "one.toml"), "--json"])
    np.testing.assert_allclose(d["force_N"][0], single["force_N"], rtol=1e-12)
    # a silhouette batch goes through the per-pose loop and gives the same numbers for a convex target
    d2 = run_json(capsys, ["force", write(tmp_path, text), "--json", "--contour", "silhouette"])
    np.testing.assert_allclose(d2["force_N"], d["force_N"], rtol=1e-9)


def test_flux_fraction_key_equals_profile_C(capsys, tmp_path):
    import math

    ff = 1 - math.exp(-3.0)
    a = run_json(capsys, ["force", write(tmp_path, SEED), "--json"])
    b = run_json(capsys, ["force", write(tmp_path, SEED.replace("profile_C = 6.0", f"flux_fraction = {ff!r}"), "b.toml"),
                          "--json"])
    np.testing.assert_allclose(a["force_N"], b["force_N"], rtol=1e-12)


def test_rotation_matrix_pose(capsys, tmp_path):
    from ionshepherd.frames import krylov_matrix

    R = krylov_matrix(0, np.radians(45), np.radians(45))
    rows = ", ".join("[" + ", ".join(repr(float(v)) for v in row) + "]" for row in R)
    text = SEED.replace("krylov_deg = [0.0, 45.0, 45.0]", f"rotation_matrix = [{rows}]")
    a = run_json(capsys, ["force", write(tmp_path, SEED), "--json"])
    b = run_json(capsys, ["force", write(tmp_path, text, "r.toml"), "--json"])
    np.testing.assert_allclose(a["force_N"], b["force_N"], rtol=1e-12)


@pytest.mark.parametrize("old,new,expect", [
    ("density_m3 = 2.6e16", "", "[beam] density_m3: missing"),
    ("density_m3 = 2.6e16", "density_m3 = -2.6e16", "[beam] density_m3"),
    ("density_m3 = 2.6e16", "density_m3 = nan", "finite"),
    ("density_m3 = 2.6e16", "densty_m3 = 2.6e16", "did you mean 'density_m3'"),
    ("length_m = 2.6", "length_m = \"long\"", "[target] length_m"),
    ("shape = \"cylinder\"", "shape = \"torus\"", "[target] shape"),
    ("position_m = [0.0, 0.0, 7.0]", "position_m = [0.0, 7.0]", "[pose] position_m"),
    ("position_m = [0.0, 0.0, 7.0]", "position_m = [0.0, 0.0, -7.0]", "[pose] position_m: the target reaches behind"),
    ("profile_C = 6.0", "profile_C = 6.0\nflux_fraction = 0.95", "not both"),
    ("[target]", "[targte]", "unknown table"),
    ("divergence_deg = 15.0", "divergence_deg = 95.0", "[beam] divergence_deg"),
])
def test_bad_scenarios_give_one_clear_error(capsys, tmp_path, old, new, expect):
    path = write(tmp_path, SEED.replace(old, new))
    assert main(["force", path, "--json"]) == 2
    out = capsys.readouterr()
    assert out.out == ""  # nothing on stdout on failure
    assert expect in out.err and "Traceback" not in out.err
    assert out.err.count("\n") == 1


def test_missing_and_invalid_files(capsys, tmp_path):
    assert main(["force", str(tmp_path / "nope.toml")]) == 2
    assert "not found" in capsys.readouterr().err
    bad = write(tmp_path, "[beam\nx=1")
    assert main(["force", bad]) == 2
    assert "not valid TOML" in capsys.readouterr().err


def test_mesh_target_from_file(capsys, tmp_path):
    import trimesh

    trimesh.creation.box(extents=[1.0, 2.0, 1.5]).export(tmp_path / "box.stl")
    text = SEED.split("[target]")[0] + '[target]\nshape = "mesh"\nfile = "box.stl"\n\n[pose]\nposition_m = [0, 0, 6.0]\n'
    d_mesh = run_json(capsys, ["force", write(tmp_path, text), "--json"])
    text_box = SEED.split("[target]")[0] + '[target]\nshape = "box"\nsize_m = [1.0, 2.0, 1.5]\n\n[pose]\nposition_m = [0, 0, 6.0]\n'
    d_box = run_json(capsys, ["force", write(tmp_path, text_box, "b.toml"), "--json"])
    np.testing.assert_allclose(d_mesh["force_N"], d_box["force_N"], rtol=1e-12, atol=1e-20)


def test_version_and_module_entry_point(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("ionshepherd ") and "numpy" in out and "shapely" in out
    r = subprocess.run([sys.executable, "-m", "ionshepherd"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "scipy" in r.stdout


def test_surface_options_in_the_force_table(capsys, tmp_path):
    # the surface method through [force]; on a convex target in the cone it equals the contour method
    # (both exact: 1e-9 allows for the different summation order over facets)
    text = SEED + '\n[force]\nmethod = "surface"\nshadowing = "exact"\ntolerance = 1e-5\n'
    d = run_json(capsys, ["force", write(tmp_path, text), "--json"])
    ref = run_json(capsys, ["force", write(tmp_path, SEED, "c.toml"), "--json"])
    assert d["method"] == "surface"
    np.testing.assert_allclose(d["force_N"], ref["force_N"], rtol=1e-9)
    bad = SEED + '\n[force]\nmethod = "surface"\nshadowing = "fuzzy"\n'
    assert main(["force", write(tmp_path, bad, "bad.toml")]) == 2
    assert "[force] shadowing" in capsys.readouterr().err


def test_hubble_example_published_dimensions(capsys, examples_dir):
    # examples/hubble.toml (NASA "Hubble Essentials"): the 3-D surface integration equals the exact
    # silhouette in the cone (both exact; 1e-9 allows for summation order), while the convex hull fills
    # the gaps between body and wings and over-estimates F_z by more than 10 %
    path = str(examples_dir / "hubble.toml")
    surf = run_json(capsys, ["force", path, "--json"])
    sil = run_json(capsys, ["force", path, "--json", "--method", "contour", "--contour", "silhouette"])
    hull = run_json(capsys, ["force", path, "--json", "--method", "contour", "--contour", "convex"])
    np.testing.assert_allclose(surf["force_N"], sil["force_N"], rtol=1e-9)
    assert hull["force_N"][2] > 1.1 * sil["force_N"][2]
    from ionshepherd.io.scenarios.beam import compound_from_table
    from ionshepherd.io.scenario import load_scenario

    ct = compound_from_table(load_scenario(path).table("target"), "hubble")
    assert ct.mass.mass_kg == pytest.approx(12247.0, rel=1e-3)  # the published post-SM4 mass
