"""Photo files: :func:`ionshepherd.io.images.write_png` and :func:`ionshepherd.io.images.read_image`."""

import numpy as np
import pytest

from ionshepherd.beam import camera as cm
from ionshepherd.beam.projection import Pose
from ionshepherd.beam.targets import plate
from ionshepherd.errors import InputError
from ionshepherd.io.images import read_image, write_png


def _cam(N=64, M=80, delta=1e-5, f=0.01):
    return cm.Camera((N, M), delta, f)


def test_unreadable_and_missing_files(tmp_path):
    bad = tmp_path / "photo.png"
    bad.write_bytes(b"this is not a PNG")
    with pytest.raises(InputError, match="image: cannot read"):
        read_image(bad)
    with pytest.raises(InputError, match="image: .* not found"):
        read_image(tmp_path / "nope.png")


def test_png_round_trip_and_no_overwrite(tmp_path):
    g = np.linspace(0, 1, 48 * 32).reshape(32, 48)
    p8 = write_png(tmp_path / "a.png", g)
    assert np.max(np.abs(read_image(p8) - g)) <= 0.5 / 255 + 1e-12
    p16 = write_png(tmp_path / "b.png", g, bit_depth=16)
    assert np.max(np.abs(read_image(p16) - g)) <= 0.5 / 65535 + 1e-12
    with pytest.raises(FileExistsError):
        write_png(p8, g, overwrite=False)


def test_jpeg_and_colour_photos_are_read(tmp_path):
    from PIL import Image

    rgb = np.zeros((80, 64, 3), np.uint8)
    rgb[40:60, 10:30] = (200, 200, 200)
    Image.fromarray(rgb).save(tmp_path / "p.jpg", quality=95)
    ic = cm.extract_contour(read_image(tmp_path / "p.jpg"), _cam(), correct=False)  # Otsu: middle of the flat optimum
    # JPEG ringing moves the edge by a fraction of a pixel at most: the area within 5 % of 400 px
    assert ic.sensor.area / (1e-5) ** 2 == pytest.approx(400, rel=0.05)


def test_a_folder_is_not_an_image(tmp_path):
    with pytest.raises(InputError, match="is a folder, not an image file"):
        read_image(tmp_path)


def test_a_rendered_image_is_written_as_its_grey_image(tmp_path):
    img = cm.render(plate([1.0, 1.0]), Pose([0, 0, 5.0], np.eye(3)), cm.Camera((32, 32), 1e-4, 0.01), supersample=1)
    p = write_png(tmp_path / "r.png", img, bit_depth=16)
    assert np.max(np.abs(read_image(p) - img.grey)) <= 0.5 / 65535 + 1e-12


def test_the_physics_takes_arrays_not_paths(tmp_path):
    p = write_png(tmp_path / "s.png", np.pad(np.ones((20, 20)), 30))
    with pytest.raises(InputError, match="image: got the path"):
        cm.extract_contour(p, _cam(80, 80), threshold=0.5, correct=False)
    with pytest.raises(InputError, match="image: got the path"):
        cm.extract_contour(str(p), _cam(80, 80), threshold=0.5, correct=False)
