"""The force methods' registry, the one result schema, the batch of any method, and the short reprs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ionshepherd.beam import camera as cm
from ionshepherd.beam import targets
from ionshepherd.beam.force import (
    METHODS,
    BatchForceResult,
    ForceResult,
    beam_force,
    beam_force_batch,
    force_from_contour,
    method_options,
)
from ionshepherd.beam.plume import Plume
from ionshepherd.beam.projection import Pose, target_contour
from ionshepherd.errors import InputError

PLUME = Plume.seed001_example()
POSE = Pose.from_krylov([0.0, 0.0, 7.0], [10.0, 20.0, 0.0])
KEYS = ["method", "contour", "target", "plume_model", "beam_momentum_flux_N", "force_N", "torque_Nm",
        "intercepted_fraction", "momentum_transfer_efficiency", "contour_area_m2", "projection_distance_m",
        "diagnostics"]


def _cyl():
    return targets.cylinder(2.6, 2.2, 64, name="seed-cylinder")


@pytest.mark.parametrize("method, contour, kind", [("contour", "convex", "convex"), ("grid", "concave", "concave"),
                                                   ("surface", "convex", "silhouette")])
def test_one_schema_for_every_method(method, contour, kind):
    r = beam_force(_cyl(), POSE, PLUME, method=method, contour=contour, projection_distance_m=0.2)
    d = r.as_dict()
    assert list(d) == KEYS
    json.dumps(d)  # plain JSON
    assert (d["method"], d["contour"], d["target"], d["plume_model"]) == (method, kind, "seed-cylinder", "conical")
    assert d["beam_momentum_flux_N"] == PLUME.momentum_flux_N
    assert d["momentum_transfer_efficiency"] == d["force_N"][2] / PLUME.momentum_flux_N
    assert d["projection_distance_m"] == 0.2 and d["contour_area_m2"] > 0


def test_surface_without_contour_has_no_contour_kind():
    r = beam_force(_cyl(), POSE, PLUME, method="surface", shadowing="sampled", max_level=2, with_contour=False)
    assert r.contour is None and r.as_dict()["contour"] is None and r.as_dict()["contour_area_m2"] is None


def test_force_from_contour_takes_the_labels_from_its_arguments():
    g = target_contour(_cyl(), POSE, 1.0, "convex")
    r = force_from_contour(g, PLUME, POSE.position_m)
    assert (r.contour_kind, r.target, r.plume_model) == (None, None, "conical")
    r = force_from_contour(g, PLUME, POSE.position_m, contour_kind="image", target_name="photo")
    assert (r.as_dict()["contour"], r.as_dict()["target"], r.diagnostics["contour_kind"]) == ("image", "photo", "image")


def test_methods_is_a_registry_with_one_signature(monkeypatch):
    assert list(METHODS) == ["grid", "contour", "surface"] and " or ".join(METHODS) == "grid or contour or surface"
    assert method_options("contour") == ("truncate_at_divergence", "allow_near_field")
    assert set(method_options("grid")) == {"rings", "sectors", "node_rule", "area_rule", "center_rule",
                                           "allow_near_field"}
    calls = []

    def twice(target, pose, plume, *, contour, projection_distance_m, concave_ratio, scale=2.0):
        calls.append((contour, projection_distance_m, concave_ratio, scale))
        r = METHODS["contour"](target, pose, plume, contour=contour, projection_distance_m=projection_distance_m,
                               concave_ratio=concave_ratio)
        return ForceResult(scale * r.force_N, scale * r.torque_Nm, r.intercepted_fraction, "twice", r.contour,
                           projection_distance_m)

    monkeypatch.setitem(METHODS, "twice", twice)
    r = beam_force(_cyl(), POSE, PLUME, method="twice", contour="silhouette", scale=3.0)
    assert calls == [("silhouette", 1.0, 0.3, 3.0)] and r.method == "twice"
    np.testing.assert_array_equal(r.force_N, 3.0 * beam_force(_cyl(), POSE, PLUME, method="contour", contour="silhouette").force_N)


@pytest.mark.parametrize("method, option", [("contour", "rings"), ("grid", "truncate_at_divergence"),
                                            ("surface", "node_rule")])
def test_an_option_the_method_does_not_take_is_named(method, option):
    with pytest.raises(InputError, match=f"force.{option}: is not an option of the '{method}' method"):
        beam_force(_cyl(), POSE, PLUME, method=method, **{option: 1})
    with pytest.raises(InputError, match=f"force.{option}"):
        beam_force_batch(_cyl(), [[0, 0, 7.0]], [np.eye(3)], PLUME, method=method, **{option: 1})


def test_batch_of_any_method_goes_through_beam_force():
    t = _cyl()
    B = np.array([[0.0, 0.0, 7.0], [0.3, -0.2, 8.0]])
    R = np.stack([POSE.rotation, np.eye(3)])
    for method, opts in (("grid", dict(rings=20, sectors=60)), ("surface", {}), ("contour", {})):
        b = beam_force_batch(t, B, R, PLUME, contour="silhouette", method=method, **opts)
        for i in range(2):
            r = beam_force(t, Pose(B[i], R[i]), PLUME, method=method, contour="silhouette", **opts)
            np.testing.assert_array_equal(b.force_N[i], r.force_N)
            np.testing.assert_allclose(b.torque_Nm[i], r.torque_Nm, rtol=1e-14, atol=1e-20)
            assert b.intercepted_fraction[i] == r.intercepted_fraction
        assert b.method == method and b.target == t.name


def test_batch_schema_and_dataframe():
    t = _cyl()
    B = np.array([[0.0, 0.0, 7.0], [0.3, -0.2, 8.0], [0.0, 0.5, 9.0]])
    b = beam_force_batch(t, B, np.broadcast_to(POSE.rotation, (3, 3, 3)), PLUME)
    assert isinstance(b, BatchForceResult) and len(b) == 3
    d = b.as_dict()
    assert set(d) == set(KEYS) - {"contour_area_m2", "diagnostics"} | {"position_m"}
    json.dumps(d)
    assert d["position_m"] == B.tolist() and d["contour"] == "convex" and d["target"] == "seed-cylinder"
    assert len(d["force_N"]) == len(d["momentum_transfer_efficiency"]) == 3
    df = b.to_dataframe()
    assert list(df.columns) == ["x_m", "y_m", "z_m", "force_x_N", "force_y_N", "force_z_N", "torque_x_Nm",
                                "torque_y_Nm", "torque_z_Nm", "intercepted_fraction", "momentum_transfer_efficiency"]
    np.testing.assert_array_equal(df["force_z_N"], b.force_N[:, 2])
    np.testing.assert_array_equal(df["z_m"], B[:, 2])
    np.testing.assert_array_equal(df["momentum_transfer_efficiency"], b.force_N[:, 2] / PLUME.momentum_flux_N)


def test_reprs_are_short():
    t = _cyl()
    cam = cm.Camera.framing(t, POSE, pixels=(64, 64))
    img = cm.render(t, POSE, cam, supersample=2)
    photo = cm.force_from_image(img, cam, PLUME, z0_m=7.0)
    B = np.array([[0.0, 0.0, 7.0], [0.0, 0.0, 8.0]])
    objs = [t, POSE, cam, img, photo.contour, photo, beam_force(t, POSE, PLUME),
            beam_force_batch(t, B, np.broadcast_to(np.eye(3), (2, 3, 3)), PLUME)]
    for o in objs:
        r = repr(o)
        assert "\n" not in r and len(r) < 200 and "array" not in r, r
    assert repr(t) == "Target('seed-cylinder', 130 vertices, 256 faces, closed, extent 1.703 m)"  # sqrt(1.3^2 + 1.1^2)
    assert repr(Pose([0, 0, 7.0], np.eye(3))) == "Pose(position_m=[0, 0, 7], rotation 0 deg)"


def test_photo_result_keeps_its_keys():
    t = _cyl()
    cam = cm.Camera.framing(t, POSE, pixels=(64, 64))
    d = cm.force_from_image(cm.render(t, POSE, cam, supersample=2), cam, PLUME, z0_m=7.0).as_dict()
    assert list(d) == ["force_N", "torque_Nm", "intercepted_fraction", "method", "contour_area_m2",
                       "projection_distance_m", "diagnostics", "threshold", "threshold_level", "corrected", "z0_m", "blobs",
                       "holes", "touches_border", "min_blob_area_px", "min_hole_area_px", "dropped_blobs",
                       "filled_holes", "dropped_area_px", "contour_points", "torque_is_estimate",
                       "center_of_mass_estimate_m"]
    assert d["diagnostics"]["contour_kind"] == "image"
