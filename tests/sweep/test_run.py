"""Dask runs (issue 8): equal to serial, failures recorded, a killed worker's cases rerun.

The Dask tests share one 2-worker local cluster (processes); the worker-kill test has its own.
"""

from __future__ import annotations

import os
import signal

import pytest

from ionshepherd import sweep as S

from .helpers import _assert_same_frames, _attitude, _frame, _sweep


def _cluster(n=2, **config):
    import logging

    import dask
    import distributed

    with dask.config.set(config):
            cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=":0", silence_logs=logging.ERROR)
    return cluster, distributed.Client(cluster)


@pytest.fixture(scope="module")
def client():
    pytest.importorskip("distributed")
    cluster, c = _cluster(2)
    yield c
    c.close()
    cluster.close()


def test_dask_equals_serial(client, tmp_path):
    sw = _attitude(6, batch_size=7)
    rep = S.run_sweep(sw, tmp_path / "dask", client=client, progress=False)
    assert rep.n_workers == 2 and rep.n_run == sw.n_cases and rep.n_failed == 0
    S.run_sweep_serial(sw, tmp_path / "serial", progress=False)
    _assert_same_frames(_frame(tmp_path / "dask"), _frame(tmp_path / "serial"))
    workers = set(S.SweepStore(tmp_path / "dask").read()["worker"])
    assert len(workers) == 2  # both workers took batches


def test_dask_records_failures_and_resumes(client, tmp_path):
    sw = _sweep([{"key": "pose.position_m[2]", "values": [7.0, 0.5, 9.0, 0.2, 12.0]}],
                overrides={"target": {"segments": 64}}, batch_size=1)

    def stop(k, n):
        if k == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        S.run_sweep(sw, tmp_path / "st", client=client, progress=False, on_batch=stop)
    rep = S.run_sweep(sw, tmp_path / "st", client=client, progress=False, resume=True)
    assert rep.n_skipped == 2 and rep.n_run == 3
    df = S.SweepStore(tmp_path / "st").read()
    assert list(df["case_id"]) == [0, 1, 2, 3, 4]
    assert list(df["status"]) == ["ok", "error", "ok", "error", "ok"]
    assert df["error"][1].startswith("InputError") and df["force_N"][1] is None


@pytest.mark.parametrize("allowed_failures", [3, 0], ids=["rescheduled", "resubmitted"])
def test_worker_killed_mid_run_has_its_cases_rerun(tmp_path, allowed_failures):
    """A busy worker is SIGKILLed: its batch is rescheduled by the scheduler (Dask's default allows 3 deaths
    of a task's workers), or, with allowed-failures = 0, comes back as KilledWorker and the sweep resubmits it."""
    pytest.importorskip("distributed")
    # seed's grid method, costly enough (~0.1 s a case) that a batch is in flight when its worker is killed
    sw = _sweep([{"key": "beam.divergence_deg", "linspace": [10.0, 20.0, 10]}],
                overrides={"target": {"segments": 64}, "force": {"method": "grid", "rings": 300, "sectors": 720}},
                batch_size=2)
    cluster, c = _cluster(2, **{"distributed.scheduler.allowed-failures": allowed_failures})
    logs = []
    killed = []
    try:
        def kill(k, n):
            if killed:
                return
            busy = [w for w, keys in c.processing().items() if keys]
            if not busy:
                return
            pid = c.run(os.getpid, workers=[busy[0]])[busy[0]]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

        rep = S.run_sweep(sw, tmp_path / "st", client=c, progress=False, on_batch=kill, log=logs.append)
    finally:
        c.close()
        cluster.close()
    assert killed, "no worker was busy when a batch came back"
    with pytest.raises(ProcessLookupError):
        os.kill(killed[0], 0)
    assert rep.n_run == sw.n_cases and rep.n_failed == 0 and rep.n_lost == 0
    assert any("resubmitting" in m for m in logs) == (allowed_failures == 0)
    S.run_sweep_serial(sw, tmp_path / "serial", progress=False)
    _assert_same_frames(_frame(tmp_path / "st"), _frame(tmp_path / "serial"))
