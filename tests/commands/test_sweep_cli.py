"""``ionshepherd sweep`` and ``ionshepherd sweep-plot`` (issue 8)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ionshepherd.cli import main
from ionshepherd import sweep as S
from ionshepherd.sweep.evaluate import _pose_only

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "sweeps"


def _write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text.replace("@EX@", str(ROOT / "examples")))
    return p


POSES = """
[sweep]
scenario = "@EX@/seed001_cylinder.toml"
command = "force"
outputs = ["force_N", "intercepted_fraction"]
batch_size = {batch}

[scenario.target]
segments = 32

[[parameter]]
key = "pose.krylov_deg[1]"
arange = [0, 360, {step}]

[[parameter]]
key = "pose.krylov_deg[2]"
arange = [0, 180, {step}]
"""


def test_sweep_serial_json_resume_and_refusal(tmp_path, capsys):
    sw = _write(tmp_path, POSES.format(batch=10, step=30))
    out = tmp_path / "st"
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(out), "--json", "--no-progress"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["n_cases"] == rep["n_run"] == 12 * 6 and rep["n_failed"] == 0
    df = S.SweepStore(out).read()
    assert list(df["case_id"]) == list(range(72)) and set(df["status"]) == {"ok"}
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(out), "--no-progress"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(out), "--resume", "--json", "--no-progress"]) == 0
    assert json.loads(capsys.readouterr().out)["n_run"] == 0


def test_bad_sweep_file_names_the_key(tmp_path, capsys):
    sw = _write(tmp_path, POSES.format(batch=10, step=30).replace("krylov_deg[2]", "krylov_dig[2]"))
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "[parameter[1]] key" in err and "krylov_deg" in err
    assert not (tmp_path / "x").exists()  # nothing written on failure


def test_a_misspelt_output_stops_after_the_first_batch(tmp_path, capsys):
    """An output the result does not have fails every case: the run stops after the first batch with one
    line naming [sweep] outputs and the likely name (exit 2), and leaves no store behind, so the fixed
    sweep runs into the same --out."""
    sw = _write(tmp_path, POSES.format(batch=10, step=90).replace('"intercepted_fraction"', '"intercepted_fractoin"'))
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(tmp_path / "st"), "--no-progress"]) == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]  # after the sweep's own header line
    assert last.startswith("ionshepherd sweep: error: [sweep] outputs") and "did you mean 'intercepted_fraction'" in last
    assert not (tmp_path / "st").exists()
    fixed = _write(tmp_path, POSES.format(batch=10, step=90))
    assert main(["sweep", str(fixed), "--workers", "0", "--out", str(tmp_path / "st"), "--no-progress"]) == 0


def test_a_bad_base_scenario_leaves_no_store(tmp_path, capsys):
    """A pose-only force sweep reads its base scenario once: a bad value there (here through the sweep's
    [scenario.beam]) is refused before the store is made, so the fixed sweep needs neither --resume nor a
    new --out."""
    text = POSES.format(batch=10, step=90)
    sw = _write(tmp_path, text.replace("[scenario.target]", "[scenario.beam]\ndensity_m3 = nan\n\n[scenario.target]"))
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(tmp_path / "st"), "--no-progress"]) == 2
    assert "density_m3" in capsys.readouterr().err
    assert not (tmp_path / "st").exists()
    sw = _write(tmp_path, text)
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(tmp_path / "st"), "--no-progress"]) == 0


def test_local_cluster_equals_serial(tmp_path, capsys):
    pytest.importorskip("distributed")
    sw = _write(tmp_path, POSES.format(batch=8, step=45))
    assert main(["sweep", str(sw), "--workers", "2", "--out", str(tmp_path / "dask"), "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "2 workers" in err and "dashboard" in err
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(tmp_path / "serial"), "--no-progress"]) == 0
    a, b = S.SweepStore(tmp_path / "dask").read(), S.SweepStore(tmp_path / "serial").read()
    assert np.array_equal(np.stack(a["force_N"]), np.stack(b["force_N"]))
    assert len(S.SweepStore(tmp_path / "dask").parts()) == 8  # 32 cases: at least 4 batches per worker


def test_killed_process_resumed(tmp_path):
    """SIGKILL a serial sweep once some part files exist; --resume completes it, equal to an uninterrupted run."""
    sw = _write(tmp_path, POSES.format(batch=6, step=10).replace("segments = 32", "segments = 128"))
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "ionshepherd", "sweep", str(sw), "--workers", "0", "--out", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        t0 = time.time()
        while len(list(out.glob("part-*.parquet"))) < 3 and time.time() - t0 < 60 and proc.poll() is None:
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    done = S.SweepStore(out).done_ids()
    total = 36 * 18
    assert 18 <= len(done) < total, "the sweep finished before it could be killed"
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(out), "--resume", "--no-progress"]) == 0
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(tmp_path / "full"), "--no-progress"]) == 0
    a, b = S.SweepStore(out).read(), S.SweepStore(tmp_path / "full").read()
    assert list(a["case_id"]) == list(range(total))
    assert np.array_equal(np.stack(a["force_N"]), np.stack(b["force_N"]))


def test_sweep_plot_line_map_hist_and_efficiency(tmp_path, capsys):
    sw = _write(tmp_path, """
[sweep]
scenario = "@EX@/seed001_cylinder.toml"
command = "force"
outputs = ["momentum_transfer_efficiency", "force_N"]
samples = 3
seed = 5

[scenario.target]
segments = 32

[[parameter]]
key = "target"
values = [{ shape = "sphere", diameter_m = 2.2, subdivisions = 2 }, { shape = "plate", size_m = [2.2, 2.2] }]
labels = ["sphere", "plate"]

[[parameter]]
key = "pose.position_m[2]"
linspace = [4.0, 12.0, 3]

[[parameter]]
key = "beam.divergence_deg"
values = [10.0, 20.0]

[[parameter]]
key = "pose.position_m[0]"
distribution = "normal"
mean = 0.0
std = 0.2
""")
    out = tmp_path / "st"
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(out), "--no-progress",
                 "--plot", str(tmp_path / "plots")]) == 0
    pngs = sorted(p.name for p in (tmp_path / "plots").glob("*.png"))
    assert "map_momentum_transfer_efficiency.png" in pngs and "hist_momentum_transfer_efficiency.png" in pngs
    capsys.readouterr()
    assert main(["sweep-plot", str(out), "--kind", "efficiency", "--out", str(tmp_path / "eff")]) == 0
    assert (tmp_path / "eff" / "efficiency_map.png").stat().st_size > 10_000
    assert main(["sweep-plot", str(out), "-q", "force_N[2]", "--x", "beam.divergence_deg", "--kind", "line",
                 "--where", "target=plate", "--out", str(tmp_path / "line")]) == 0
    assert (tmp_path / "line" / "line_force_N_2.png").exists()
    assert main(["sweep-plot", str(out), "-q", "force_N", "--out", str(tmp_path / "bad")]) == 2
    assert "name one component" in capsys.readouterr().err
    # the efficiency is F_z over the beam thrust; on a plate filling the cone at 4 m it is close to the flux share
    df = S.SweepStore(out).read()
    eff = np.asarray(df["momentum_transfer_efficiency"])
    assert np.all((eff > 0) & (eff < 1))


def test_examples_load():
    for f in sorted(EX.glob("*.toml")):
        sw = S.load_sweep(f)
        assert sw.n_cases > 0
    att = S.load_sweep(EX / "attitude_map.toml")
    assert att.n_cases == 72 * 72 * 36 and _pose_only(att)


def test_attitude_map_half_turn_in_psi_is_the_other_half():
    """Why the attitude map runs psi over 0..175 deg: psi + 180 deg gives the same force (the cylinder's symmetry)."""
    from ionshepherd.beam import targets
    from ionshepherd.beam.force import beam_force_batch
    from ionshepherd.beam.plume import Plume
    from ionshepherd.frames import krylov_matrices

    rng = np.random.default_rng(3)
    a = np.round(rng.uniform(0, 360, (300, 3)) / 5) * 5
    b = a.copy()
    b[:, 2] += 180
    cyl, pl, B = targets.cylinder(2.6, 2.2, 64), Plume.seed001_example(), np.tile([0.0, 0.0, 7.0], (300, 1))
    fa = beam_force_batch(cyl, B, krylov_matrices(np.radians(a)), pl).force_N
    fb = beam_force_batch(cyl, B, krylov_matrices(np.radians(b)), pl).force_N
    np.testing.assert_allclose(fa, fb, rtol=0, atol=1e-15)


def test_existing_scheduler_is_used_unchanged(tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    import logging

    sw = _write(tmp_path, POSES.format(batch=8, step=90))
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0",
                                       silence_logs=logging.ERROR)
    try:
        assert main(["sweep", str(sw), "--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "st"),
                     "--json", "--no-progress"]) == 0
        rep = json.loads(capsys.readouterr().out)
        assert rep["scheduler"] == cluster.scheduler_address and rep["n_workers"] == 1 and rep["n_failed"] == 0
        assert len(cluster.workers) == 1  # the sweep neither added nor closed workers
    finally:
        cluster.close()
    assert main(["sweep", str(sw), "--scheduler", "tcp://127.0.0.1:1", "--workers", "2", "--out",
                 str(tmp_path / "x")]) == 2


def test_unreachable_scheduler_damaged_part_and_resume_without_store_are_one_line_errors(tmp_path, capsys):
    sw = _write(tmp_path, POSES.format(batch=36, step=30))
    out = tmp_path / "st"
    # nothing listens on port 1: a short error naming the fix, and no store left behind to refuse a rerun
    t0 = time.perf_counter()
    assert main(["sweep", str(sw), "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1", "--out", str(out),
                 "--no-progress"]) == 2
    assert time.perf_counter() - t0 < 20
    err = capsys.readouterr().err
    assert "--scheduler tcp://127.0.0.1:1" in err and "Traceback" not in err
    assert not (out / S.SweepStore.MANIFEST).exists()
    # --resume with no store refuses, like campaign --resume
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(out), "--resume", "--no-progress"]) == 2
    assert "no sweep to resume" in capsys.readouterr().err and not out.exists()
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(out), "--no-progress"]) == 0
    parts = S.SweepStore(out).parts()
    assert len(parts) >= 2
    umask = os.umask(0)
    os.umask(umask)
    assert all(p.stat().st_mode & 0o777 == 0o666 & ~umask for p in parts)  # not mkstemp's 0600
    capsys.readouterr()
    parts[1].write_bytes(parts[1].read_bytes()[:100])  # truncated: a damaged part file
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(out), "--resume", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert parts[1].name in err and "delete it" in err and "Traceback" not in err


def test_efficiency_map_example_includes_the_compound_targets():
    sw = S.load_sweep(EX / "efficiency_map.toml")
    (target,) = [p for p in sw.parameters if p.key == "target"]
    names = {v.get("name") for v in target.values}
    assert {"upper stage", "satellite bus"} <= names
    assert sw.base["force"]["contour"] == "silhouette" and sw.n_cases <= 300
    ids = [i for i in range(sw.n_cases) if S.case_parameters(sw, [i])[0]["target"]["shape"] == "compound"][::9]
    rows = S.evaluate_batch(sw, ids)
    assert rows and all(r["status"] == "ok" for r in rows), [r["error"] for r in rows]
    assert all(0 < r["out:momentum_transfer_efficiency"] <= 1.0 + 1e-9 for r in rows)


def test_sweep_plot_writes_beside_the_store_and_the_store_stays_readable(tmp_path, capsys):
    """Issue 13: plots inside the store made ``pd.read_parquet(STORE)`` fail (it reads every file under
    the folder as Parquet); they go to ``STORE_plots`` and a folder inside the store is refused."""
    pd = pytest.importorskip("pandas")
    sw = _write(tmp_path, POSES.format(batch=10, step=90))
    out = tmp_path / "st"
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(out), "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["sweep-plot", str(out)]) == 0
    written = [Path(p) for p in capsys.readouterr().out.split()]
    assert written and all(p.parent == tmp_path / "st_plots" for p in written)
    assert not any(p.suffix == ".png" for p in out.rglob("*"))
    assert len(pd.read_parquet(out)) == 4 * 2  # krylov_deg[1] in 0, 90, 180, 270; [2] in 0, 90
    for argv in (["sweep-plot", str(out), "--out", str(out / "plots")],
                 ["sweep", str(sw), "--workers", "0", "--out", str(tmp_path / "st2"), "--plot",
                  str(tmp_path / "st2" / "plots"), "--no-progress"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "inside the sweep store" in err[0] and "read_parquet" in err[0], err
    assert not (tmp_path / "st2").exists()  # refused before any case ran


def test_sweep_plot_ignored_flags_warn(tmp_path, capsys):
    sw = _write(tmp_path, POSES.format(batch=10, step=90))
    out = tmp_path / "st"
    assert main(["sweep", str(sw), "--workers", "0", "--out", str(out), "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["sweep-plot", str(out), "-q", "force_N[2]", "--kind", "line", "--x", "pose.krylov_deg[1]",
                 "--y", "pose.krylov_deg[2]", "--out", str(tmp_path / "p")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["ionshepherd sweep-plot: warning: --y is ignored: --kind line draws against --x only "
                   "(use --kind map for two parameters)"]


def test_roundoff_quantity_is_not_mapped(tmp_path, monkeypatch):
    """A sphere on the beam's axis has no lateral force: F_x is round-off (1e-21 N beside F_z ~ 0.07 N)
    and its map says so instead of drawing a colour map of the noise; F_z is mapped."""
    pd = pytest.importorskip("pandas")
    import ionshepherd.io.plots as plots
    from ionshepherd.io.plots.sweep import plot_map, quantity_scale

    rng = np.random.default_rng(0)
    x, y = np.meshgrid([4.0, 8.0, 12.0], [10.0, 20.0])
    force = [[float(a), float(b), 0.07 / z] for a, b, z in zip(rng.normal(0, 3e-21, x.size),
                                                                 rng.normal(0, 3e-21, x.size), x.ravel())]
    df = pd.DataFrame({"pose.position_m[2]": x.ravel(), "beam.divergence_deg": y.ravel(), "force_N": force})
    assert quantity_scale(df, "force_N[0]") == pytest.approx(0.07 / 4, rel=1e-12)  # the vector's largest norm
    figs = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path, **kw: figs.append(fig) or path)
    plot_map(df, "pose.position_m[2]", "beam.divergence_deg", "force_N[0]", tmp_path / "fx.png")
    plot_map(df, "pose.position_m[2]", "beam.divergence_deg", "force_N[2]", tmp_path / "fz.png")
    from matplotlib.collections import QuadMesh

    fx, fz = figs
    assert not any(isinstance(c, QuadMesh) for ax in fx.axes for c in ax.collections)
    assert "is 0 in every case" in " ".join(t.get_text() for t in fx.axes[0].texts)
    assert any(isinstance(c, QuadMesh) for c in fz.axes[0].collections)
    assert fz.axes[0].get_xlabel() == "position z (m)" and fz.axes[0].get_ylabel() == "beam divergence (deg)"
    assert fz.axes[-1].get_ylabel() == "force F_z (N)"  # the colour bar


def test_constant_quantity_is_drawn_flat_without_offset_notation(tmp_path, monkeypatch):
    """Issue 13: a constant efficiency (0.47347 with last-bit noise) was drawn as ``1e-13 + 4.7347e-1`` with
    steps; the axis shows the value itself, centred, and the labels are human names."""
    pd = pytest.importorskip("pandas")
    import ionshepherd.io.plots as plots
    from ionshepherd.io.plots.sweep import plot_line

    eff = 0.47347 + np.array([0.0, 1.1e-16, -5.5e-17, 2.2e-16, 0.0])  # a few ulp of 0.47 (ulp 5.6e-17)
    df = pd.DataFrame({"beam.divergence_deg": [5.0, 10.0, 15.0, 20.0, 25.0], "momentum_transfer_efficiency": eff})
    figs = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path, **kw: figs.append(fig) or path)
    plot_line(df, "beam.divergence_deg", "momentum_transfer_efficiency", tmp_path / "l.png")
    (fig,) = figs
    ax = fig.axes[0]
    fig.canvas.draw()
    assert ax.yaxis.get_major_formatter().get_offset() == ""  # no "1e-13 + 4.7347e-1"
    lo, hi = ax.get_ylim()
    assert lo < 0.47347 < hi and hi - lo == pytest.approx(0.1 * 0.47347, rel=1e-9)  # +-5 %: flat, not steps
    assert ax.get_xlabel() == "beam divergence (deg)"
    assert ax.get_ylabel() == "momentum-transfer efficiency F_z / beam thrust"
