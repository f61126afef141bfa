"""The photo's threshold: local contrast against Otsu's level, time and accuracy in the same process.

    .venv/bin/python benchmarks/bench_threshold.py [--quick]

The seed's cylinder (512-gon, [0, 0, 7] m, Krylov [0, 45, 45] deg) photographed with the camera at the
apex, framed as in the report's resolution study, at 512, 1024 and 2048 px (512 and 1024 with
``--quick``): the time of ``extract_contour`` with ``threshold="otsu"`` and ``"local"`` (best of three;
the local contrast's one-photo memory is cleared before each), the ratio, and each photo's force error
against the exact contour force of the same mesh.  Nothing is asserted.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from ionshepherd.beam import camera as cm  # noqa: E402
from ionshepherd.beam.camera import threshold as th  # noqa: E402
from ionshepherd.beam.force import beam_force, force_from_contour  # noqa: E402
from ionshepherd.beam.plume import Plume  # noqa: E402
from ionshepherd.beam.projection import Pose  # noqa: E402
from ionshepherd.beam.targets import cylinder  # noqa: E402

PLUME = Plume(ion_mass_kg=2.2e-25, density_m3=2.6e16, velocity_m_s=38000.0, radius_m=0.1,
              divergence_rad=np.radians(15.0), mach=50.0, profile_C=6.0)


def run(quick: bool = False) -> dict:
    target = cylinder(2.6, 2.2, 512)
    pose = Pose(np.array([0.0, 0.0, 7.0]), Rotation.from_euler("xyz", [0, 45, 45], degrees=True).as_matrix())
    exact = np.asarray(beam_force(target, pose, PLUME, method="contour", projection_distance_m=0.2).force_N)
    rows = []
    for n in ((512, 1024) if quick else (512, 1024, 2048)):
        cam = cm.Camera.framing(target, pose, pixels=(n, n))
        img = cm.render(target, pose, cam, supersample=8)
        row = {"pixels": n}
        for thr in ("otsu", "local"):
            best = float("inf")
            for _ in range(3):
                th._LAST.clear()
                t0 = time.perf_counter()
                ic = cm.extract_contour(img, cam, z0_m=7.0, projection_distance_m=0.2, correct=False, threshold=thr)
                best = min(best, time.perf_counter() - t0)
            f = np.asarray(force_from_contour(ic.plane, PLUME, pose.position_m, projection_distance_m=0.2).force_N)
            row[f"{thr}_s"] = best
            row[f"{thr}_error"] = float(np.linalg.norm(f - exact) / np.linalg.norm(exact))
        row["time_ratio_local_over_otsu"] = row["local_s"] / row["otsu_s"]
        rows.append(row)
        print(f"  {n} px: Otsu {row['otsu_s'] * 1e3:.0f} ms (|dF|/|F| {row['otsu_error']:.2e}), local contrast "
              f"{row['local_s'] * 1e3:.0f} ms ({row['local_error']:.2e}): {row['time_ratio_local_over_otsu']:.2f}x the time, "
              f"{row['otsu_error'] / row['local_error']:.1f}x more accurate")
    return {"rows": rows}


if __name__ == "__main__":  # pragma: no cover
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    run(ap.parse_args().quick)
