"""``ionshepherd render`` and ``ionshepherd force --image``: the camera path on the command line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ionshepherd.io.images import read_image
from ionshepherd.cli import main

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "seed001_camera.toml"

BEAM = """
[beam]
ion_mass_kg = 2.2e-25
density_m3 = 2.6e16
velocity_m_s = 38000.0
radius_m = 0.1
divergence_deg = 15.0
mach = 50.0
profile_C = 6.0
projection_distance_m = 0.2
"""
TARGET = """
[target]
shape = "cylinder"
length_m = 2.6
diameter_m = 2.2
segments = 256

[pose]
position_m = [0.0, 0.0, 7.0]
krylov_deg = [0.0, 45.0, 45.0]
"""
CAMERA = """
[camera]
pixels = [256, 256]
pixel_size_m = 40e-6
focal_length_m = 0.016
offset_m = [0.0, 0.2, 0.0]
z0_m = 7.0
"""


def _write(tmp_path, text, name="s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_render_then_force_from_the_photo(tmp_path, capsys):
    """The photo's force agrees with the mesh's exact force: 256 x 256 pixels, so the bound is 1 % on |F|
    (the issue's criterion; measured about 0.1 % at this size, docs/camera.md)."""
    sc = _write(tmp_path, BEAM + TARGET + CAMERA)
    photo = tmp_path / "photo.png"
    assert main(["render", str(sc), "-o", str(photo)]) == 0
    assert read_image(photo).shape == (256, 256)
    capsys.readouterr()
    assert main(["force", str(sc), "--image", str(photo), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["contour"] == "image" and got["blobs"] == 1 and not got["touches_border"]
    assert main(["force", str(sc), "--json"]) == 0
    exact = json.loads(capsys.readouterr().out)
    F, E = np.array(got["force_N"]), np.array(exact["force_N"])
    assert np.linalg.norm(F - E) / np.linalg.norm(E) < 0.01


def test_render_refuses_to_overwrite(tmp_path, capsys):
    sc = _write(tmp_path, TARGET + CAMERA)
    photo = tmp_path / "photo.png"
    photo.write_bytes(b"precious")
    assert main(["render", str(sc), "-o", str(photo)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert photo.read_bytes() == b"precious"
    assert main(["render", str(sc), "-o", str(photo), "--overwrite"]) == 0
    assert read_image(photo).shape == (256, 256)


def test_render_json_and_16_bit(tmp_path, capsys):
    sc = _write(tmp_path, TARGET + CAMERA + "\n[render]\nbit_depth = 16\nnoise_sigma = 0.01\nseed = 2\n")
    photo = tmp_path / "p16.png"
    assert main(["render", str(sc), "-o", str(photo), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["pixels"] == [256, 256] and 0 < s["covered_fraction"] < 1 and s["seed"] == 2
    from PIL import Image

    with Image.open(photo) as im:
        assert im.mode.startswith("I")


@pytest.mark.parametrize("extra,where", [
    ("", "[camera] z0_m"),
    ("z0_m = 7.0\nlidar_distance_m = 7.0\n", "[camera] lidar_distance_m"),
    ("z0_m = 7.0\nthreshold = \"median\"\n", "[camera] threshold"),
    ("z0_m = 7.0\nthreshold = 1.2\n", "[camera] threshold"),
    ("z0_m = 7.0\nfocal_lenght_m = 1.0\n", "did you mean 'focal_length_m'"),
])
def test_camera_table_errors_name_the_key(tmp_path, capsys, extra, where):
    cam = "[camera]\npixels = [256, 256]\npixel_size_m = 40e-6\nfocal_length_m = 0.016\n" + extra
    sc = _write(tmp_path, BEAM + cam)
    img = tmp_path / "x.png"
    img.write_bytes(b"")
    assert main(["force", str(sc), "--image", str(img)]) == 2
    assert where in capsys.readouterr().err


def test_bad_pixels_key(tmp_path, capsys):
    sc = _write(tmp_path, BEAM + "[camera]\npixels = 1024\npixel_size_m = 1e-5\nfocal_length_m = 0.016\nz0_m = 7.0\n")
    img = tmp_path / "x.png"
    img.write_bytes(b"")
    assert main(["force", str(sc), "--image", str(img)]) == 2
    assert "[camera] pixels" in capsys.readouterr().err


def test_force_image_errors(tmp_path, capsys):
    sc = _write(tmp_path, BEAM + TARGET + CAMERA)
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image")
    assert main(["force", str(sc), "--image", str(bad)]) == 2
    assert "image: cannot read" in capsys.readouterr().err
    assert main(["force", str(sc), "--image", str(tmp_path / "none.png")]) == 2
    assert "not found" in capsys.readouterr().err
    # a photo of the wrong size
    from ionshepherd.io.images import write_png

    small = write_png(tmp_path / "small.png", np.zeros((10, 12)))
    assert main(["force", str(sc), "--image", str(small)]) == 2
    assert "pixels = [12, 10]" in capsys.readouterr().err
    # an empty (black) photo of the right size
    black = write_png(tmp_path / "black.png", np.zeros((256, 256)))
    assert main(["force", str(sc), "--image", str(black), "--json"]) == 2
    assert "image: is uniform" in capsys.readouterr().err
    # --contour is the mesh's option
    photo = tmp_path / "photo.png"
    assert main(["render", str(sc), "-o", str(photo)]) == 0
    assert main(["force", str(sc), "--image", str(photo), "--contour", "convex"]) == 2
    assert "--contour: does not apply with --image" in capsys.readouterr().err


def test_border_warning_on_the_command_line(tmp_path, capsys):
    """A field of view too narrow for the target: the force is computed and the clipping reported."""
    cam = CAMERA.replace("pixel_size_m = 40e-6", "pixel_size_m = 20e-6")
    sc = _write(tmp_path, BEAM + TARGET + cam)
    photo = tmp_path / "photo.png"
    assert main(["render", str(sc), "-o", str(photo)]) == 0
    assert "touches the image border" in capsys.readouterr().err
    assert main(["force", str(sc), "--image", str(photo), "--json"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["touches_border"] is True
    assert "contour is clipped" in cap.err


def test_render_needs_one_pose(tmp_path, capsys):
    sc = _write(tmp_path, TARGET.replace("position_m = [0.0, 0.0, 7.0]", "position_m = [[0.0, 0.0, 7.0], [0, 0, 8.0]]")
                + CAMERA)
    assert main(["render", str(sc), "-o", str(tmp_path / "p.png")]) == 2
    assert "a photo shows one" in capsys.readouterr().err
    assert not (tmp_path / "p.png").exists()


def test_force_image_plot(tmp_path, capsys):
    sc = _write(tmp_path, BEAM + TARGET + CAMERA)
    photo = tmp_path / "photo.png"
    assert main(["render", str(sc), "-o", str(photo)]) == 0
    plot = tmp_path / "plot.png"
    assert main(["force", str(sc), "--image", str(photo), "--plot", str(plot)]) == 0
    assert plot.stat().st_size > 0
    assert "F_z N" in capsys.readouterr().out


@pytest.mark.slow
def test_reproduce_seed001_camera_part(tmp_path, capsys):
    """The report part: figure 6 (both panels), the accuracy figure and the study's tables (quick mode)."""
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--only", "seed001_camera", "--quick"]) == 0
    for name in ("seed001_camera_fig6a.png", "seed001_camera_fig6b.png", "seed001_camera_accuracy.png",
                 "seed001_camera_offset.csv", "seed001_camera_z0_error.csv", "seed001_camera_resolution.csv",
                 "seed001_camera_distance.csv", "seed001_camera_fig6a.csv"):
        assert (out / name).stat().st_size > 0, name
    rows = json.loads((out / "comparisons.json").read_text())
    crit = [r for r in rows if r["quantity"].startswith("|F_photo - F_exact| / |F_exact|, corrected")][0]
    assert crit["ours"] < 0.01
    names = [r["quantity"] for r in rows]
    assert names[names.index(crit["quantity"]) + 1].startswith("|F_xy photo - F_xy exact| / |F_xy exact|")


def test_force_image_on_a_folder_says_it_is_a_folder(tmp_path, capsys):
    sc = _write(tmp_path, BEAM + CAMERA)
    d = tmp_path / "photos"
    d.mkdir()
    assert main(["force", str(sc), "--image", str(d)]) == 2
    err = capsys.readouterr().err
    assert "is a folder, not an image file" in err and "not found" not in err


def test_force_image_torque_estimate_is_labelled(tmp_path, capsys):
    """Without [camera] center_of_mass_m the JSON says the torque is an estimate and gives the guessed centre of
    mass; the text output adds a note. With it, the torque is F x B about the given point (conical model: the
    force lines pass through the apex) and z0 defaults to its depth."""
    sc = _write(tmp_path, BEAM + TARGET + CAMERA)
    photo = tmp_path / "photo.png"
    assert main(["render", str(sc), "-o", str(photo)]) == 0
    capsys.readouterr()
    assert main(["force", str(sc), "--image", str(photo), "--json"]) == 0
    est = json.loads(capsys.readouterr().out)
    assert est["torque_is_estimate"] is True and "center_of_mass_m" not in est
    assert est["center_of_mass_estimate_m"][2] == pytest.approx(7.0)
    assert main(["force", str(sc), "--image", str(photo)]) == 0
    assert "note: the torque is an estimate" in capsys.readouterr().out
    given = CAMERA.replace("z0_m = 7.0", "center_of_mass_m = [0.0, 0.0, 7.0]")
    sc2 = _write(tmp_path, BEAM + TARGET + given, "s2.toml")
    assert main(["force", str(sc2), "--image", str(photo), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["torque_is_estimate"] is False and got["center_of_mass_m"] == [0.0, 0.0, 7.0]
    assert got["z0_m"] == 7.0 and "center_of_mass_estimate_m" not in got
    assert np.allclose(got["torque_Nm"], np.cross(got["force_N"], [0, 0, 7.0]), rtol=0, atol=1e-15)
    assert main(["force", str(sc2), "--image", str(photo)]) == 0
    assert "torque about the given centre of mass" in capsys.readouterr().out
    bad = _write(tmp_path, BEAM + CAMERA.replace("z0_m = 7.0", "center_of_mass_m = [0.0, 7.0]"), "s3.toml")
    assert main(["force", str(bad), "--image", str(photo)]) == 2
    assert "[camera] center_of_mass_m" in capsys.readouterr().err


def test_force_image_noisy_photo_specks_on_the_command_line(tmp_path, capsys):
    """A noisy photo (sigma 0.15) with a fixed level between the sky and the unlit faces: one blob, the specks
    counted in the JSON; [camera] min_blob_area_px = 0 keeps them and the many-blobs warning says so."""
    sc = _write(tmp_path, BEAM + TARGET + CAMERA + "threshold = 0.25\n\n[render]\nnoise_sigma = 0.15\nseed = 3\n")
    photo = tmp_path / "noisy.png"
    assert main(["render", str(sc), "-o", str(photo)]) == 0
    capsys.readouterr()
    assert main(["force", str(sc), "--image", str(photo), "--json"]) == 0
    cap = capsys.readouterr()
    got = json.loads(cap.out)
    assert got["blobs"] == 1 and got["dropped_blobs"] > 100 and "separate blobs" not in cap.err
    sc0 = _write(tmp_path, BEAM + CAMERA + "threshold = 0.25\nmin_blob_area_px = 0\n", "s0.toml")
    assert main(["force", str(sc0), "--image", str(photo), "--json"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["blobs"] > 100 and "separate blobs remain" in cap.err
    scb = _write(tmp_path, BEAM + CAMERA + "min_blob_area_px = \"large\"\n", "sb.toml")
    assert main(["force", str(scb), "--image", str(photo)]) == 2
    assert "[camera] min_blob_area_px" in capsys.readouterr().err


def test_reproduce_criterion_rows_show_the_lateral_errors():
    """Issue 4's |F| criterion is dominated by F_z: the rows beside it give |dF_xy|/|F_xy| and each component.
    Numbers: the seed's exact force and the 1024 px photo's (docs/camera.md)."""
    from ionshepherd.reproduce.seed001_camera import criterion_comparisons

    E = np.array([-4.680e-5, 6.621e-5, 0.070997])
    F = np.array([-5.99e-5, 5.52e-5, 0.070994])
    rows = criterion_comparisons(F, F * [1, 1, 1.0125], E)
    by = {r.quantity: r for r in rows}
    crit = by["|F_photo - F_exact| / |F_exact|, corrected (issue 4: under 1 %)"]
    assert crit.ours == pytest.approx(np.linalg.norm(F - E) / np.linalg.norm(E))
    assert "F_z, which is what a photo gives well" in crit.note
    lat = by["|F_xy photo - F_xy exact| / |F_xy exact|, corrected (lateral force)"]
    assert lat.ours == pytest.approx(np.hypot(-5.99e-5 + 4.680e-5, 5.52e-5 - 6.621e-5) / np.hypot(4.680e-5, 6.621e-5))
    assert lat.ours > 100 * crit.ours
    assert by["dF_x / F_x, corrected"].ours == pytest.approx(-5.99e-5 / -4.680e-5 - 1)
    assert by["dF_y / F_y, corrected"].ours == pytest.approx(5.52e-5 / 6.621e-5 - 1)
    assert by["dF_z / F_z, corrected"].ours == pytest.approx(0.070994 / 0.070997 - 1)
    assert [r.quantity for r in rows].index(lat.quantity) == [r.quantity for r in rows].index(crit.quantity) + 1
