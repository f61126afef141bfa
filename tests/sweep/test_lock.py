"""The lock of a sweep store (issue 12): one run at a time writes a store.

Why: a ``--resume`` started while the first run still wrote ran the missing cases a second time
beside it (92,416 duplicated rows of 186,624, both runs exiting 0).  Now the run that writes holds
``STORE/_sweep.lock``; a second run is refused with one line while the owner lives, a killed
owner's lock is taken over, and the readers keep one row per case whatever is in the folder.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ionshepherd import sweep as S
from ionshepherd.cli import main
from ionshepherd.errors import IonShepherdError
from ionshepherd.sweep.lock import StoreLock, _proc_stat, _process_start

from .helpers import ROOT, _assert_same_frames, _attitude, _frame

SWEEP = """
[sweep]
scenario = "{cyl}"
command = "force"
outputs = ["force_N", "intercepted_fraction"]
batch_size = 4

[scenario.target]
segments = 32

[[parameter]]
key = "pose.krylov_deg[1]"
arange = [0, 360, 90]

[[parameter]]
key = "pose.krylov_deg[2]"
arange = [0, 180, 90]
"""


def _sweep_file(tmp_path: Path) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(SWEEP.format(cyl=ROOT / "examples" / "seed001_cylinder.toml"))
    return p


def _cli(capsys, sweep_file: Path, store: Path, *extra: str) -> tuple[int, list[str]]:
    """Exit code and the error lines of ``ionshepherd sweep`` (the first stderr line is the sweep's banner)."""
    code = main(["sweep", str(sweep_file), "--workers", "0", "--out", str(store), "--no-progress", *extra])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, [ln for ln in err.splitlines() if ": error: " in ln]


def _write_lock(store: Path, *, pid: int, host: str | None = None, age_s: float = 0.0, **more) -> Path:
    info = {"pid": pid, "host": host or socket.gethostname(), "started": "2026-12-16T05:00:00+00:00", **more}
    path = store / StoreLock.NAME
    path.write_text(json.dumps(info))
    if age_s:
        t = time.time() - age_s
        os.utime(path, (t, t))
    return path


def _dead_pid() -> int:
    """The pid of a process that has exited and been reaped (``os.kill(pid, 0)`` raises ProcessLookupError)."""
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def _snapshot(store: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(store.iterdir()) if p.is_file()}


def test_the_run_holds_the_lock_and_releases_it_on_every_way_out(tmp_path):
    sw = _attitude(4, batch_size=4)
    store = tmp_path / "st"
    seen = []

    def look(k, n):
        info = json.loads((store / StoreLock.NAME).read_text())
        seen.append(info)
        # the folder read directly while a run writes: complete part files only, the lock skipped
        import pandas as pd
        df = pd.read_parquet(store)
        assert sorted(df["case_id"]) == list(range(n))

    S.run_sweep_serial(sw, store, progress=False, on_batch=look)
    assert len(seen) == 4 and {s_["pid"] for s_ in seen} == {os.getpid()}
    assert seen[0]["host"] == socket.gethostname() and seen[0]["started"].endswith("+00:00")
    assert not (store / StoreLock.NAME).exists()  # a normal end

    for exc in (RuntimeError, KeyboardInterrupt):  # an error, Ctrl-C (SIGTERM is raised as KeyboardInterrupt)
        st2 = tmp_path / exc.__name__

        def stop(k, n, exc=exc):
            raise exc

        with pytest.raises(exc):
            S.run_sweep_serial(sw, st2, progress=False, on_batch=stop)
        assert not (st2 / StoreLock.NAME).exists()
        assert not list(st2.glob(".*tmp")), "no temporary file left"
        rep = S.run_sweep_serial(sw, st2, resume=True, progress=False)
        assert rep.n_skipped == 4 and rep.n_run == 12
        _assert_same_frames(_frame(st2), _frame(store))


@pytest.mark.parametrize("resume", [False, True], ids=["fresh", "resume"])
def test_a_live_lock_is_refused_with_one_line_and_nothing_changes(tmp_path, capsys, resume):
    """A lock with this process's own pid (alive by definition) stands for another run writing the store."""
    sf = _sweep_file(tmp_path)
    store = tmp_path / "st"
    assert _cli(capsys, sf, store)[0] == 0
    lock = _write_lock(store, pid=os.getpid(), process_start=_process_start(os.getpid()))
    before = _snapshot(store)
    code, errs = _cli(capsys, sf, store, *(["--resume"] if resume else []))
    assert code == 2 and len(errs) == 1
    assert errs[0] == (f"ionshepherd sweep: error: {store}: another sweep (pid {os.getpid()} on host "
                       f"{socket.gethostname()}, started 2026-12-16T05:00:00+00:00) is writing this store; "
                       "wait for it or stop it")
    assert _snapshot(store) == before and lock.exists()  # the other run's lock and rows untouched


def test_a_lock_held_by_a_sleeping_process_is_refused(tmp_path, capsys):
    sf = _sweep_file(tmp_path)
    store = tmp_path / "st"
    assert _cli(capsys, sf, store)[0] == 0
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time; sys.stdout.write('x\\n'); sys.stdout.flush(); "
                               "time.sleep(60)"], stdout=subprocess.PIPE)
    try:
        holder.stdout.readline()
        _write_lock(store, pid=holder.pid, process_start=_process_start(holder.pid))
        code, errs = _cli(capsys, sf, store, "--resume")
        assert code == 2 and len(errs) == 1 and f"pid {holder.pid} on host" in errs[0]
        assert "wait for it or stop it" in errs[0]
    finally:
        holder.kill()
        holder.wait()
    # its holder gone, the same lock is stale: taken over with one line
    code = main(["sweep", str(sf), "--workers", "0", "--out", str(store), "--no-progress", "--resume"])
    err = capsys.readouterr().err
    assert code == 0
    took = [ln for ln in err.splitlines() if "stale lock" in ln]
    assert len(took) == 1 and f"pid {holder.pid}" in took[0] and "is gone" in took[0]
    assert not (store / StoreLock.NAME).exists()


@pytest.mark.parametrize("case, stale", [
    ("dead pid", True),
    ("exited, not reaped", True),              # a SIGKILLed child its parent has not waited for: a zombie
    ("no such pid", True),
    ("pid reused by another process", True),   # the pid is alive, but its process started at another time
    ("machine restarted", True),               # the boot id differs
    ("other host, active", False),
    ("other host, a day and more idle", True),
    ("unreadable, young", False),              # perhaps being created this instant
    ("unreadable, old", True),
])
def test_stale_or_live(tmp_path, case, stale):
    store = tmp_path / "st"
    store.mkdir()
    me = os.getpid()
    start = _process_start(me)
    zombie = None
    if case == "dead pid":
        _write_lock(store, pid=_dead_pid())
    elif case == "exited, not reaped":
        zombie = subprocess.Popen([sys.executable, "-c", "pass"])
        t0 = time.monotonic()
        while (_proc_stat(zombie.pid) or ("?",))[0] != "Z":
            if _proc_stat(zombie.pid) is None or time.monotonic() - t0 > 30:
                zombie.wait()
                pytest.skip("no /proc/PID/stat here")
            time.sleep(0.01)
        _write_lock(store, pid=zombie.pid)
    elif case == "no such pid":
        _write_lock(store, pid=10**20)
    elif case == "pid reused by another process":
        if start is None:
            pytest.skip("no /proc/PID/stat here")
        _write_lock(store, pid=me, process_start=start + 1)
    elif case == "machine restarted":
        _write_lock(store, pid=me, boot_id="not-this-boot")
    elif case == "other host, active":
        _write_lock(store, pid=me, host="elsewhere.example", age_s=3600.0)
    elif case == "other host, a day and more idle":
        _write_lock(store, pid=me, host="elsewhere.example", age_s=StoreLock.STALE_AFTER_S + 60.0)
    else:
        (store / StoreLock.NAME).write_bytes(b"")
        if case.endswith("old"):
            t = time.time() - 2 * StoreLock.UNREADABLE_STALE_S
            os.utime(store / StoreLock.NAME, (t, t))
    logs: list[str] = []
    lock = StoreLock(store)
    if zombie is not None:
        assert "has exited" in lock.stale_reason(*lock.read()[::2])
        zombie.wait()
    if stale:
        lock.acquire(logs.append)
        assert len(logs) == 1 and "took over the stale lock" in logs[0]
        assert json.loads((store / StoreLock.NAME).read_text())["pid"] == me
        lock.release()
        assert not (store / StoreLock.NAME).exists()
    else:
        before = (store / StoreLock.NAME).read_bytes()
        with pytest.raises(IonShepherdError) as ei:
            lock.acquire(logs.append)
        msg = str(ei.value)
        assert "\n" not in msg and msg.startswith(f"{store}: ")
        if case.startswith("other host"):  # the owner named; and how it is taken over, as this host cannot ask
            assert f"another sweep (pid {me} on host elsewhere.example, started" in msg and "24 h" in msg
        else:
            assert "being created or is damaged" in msg and str(store / StoreLock.NAME) in msg
        assert (store / StoreLock.NAME).read_bytes() == before and not logs
    assert sorted(p.name for p in store.iterdir()) == ([] if stale else [StoreLock.NAME])  # no helper file left


def test_two_locks_exclude_each_other_and_release_only_their_own(tmp_path):
    a, b = StoreLock(tmp_path), StoreLock(tmp_path)
    a.acquire()
    with pytest.raises(IonShepherdError, match="another sweep"):
        b.acquire()
    b.release()  # never held: removes nothing
    assert (tmp_path / StoreLock.NAME).exists()
    a.release()
    b.acquire()
    a.release()  # released already: must not remove b's lock
    assert b.owned()
    b.release()
    assert list(tmp_path.iterdir()) == []


def test_a_lock_taken_from_a_running_sweep_stops_it(tmp_path):
    """Someone deletes the lock (or another host takes it over) while the run writes: the run stops at its
    next batch rather than write beside another run, and leaves the new owner's lock alone."""
    sw = _attitude(4, batch_size=4)
    store = tmp_path / "st"

    def steal(k, n):
        if k == 1:
            (store / StoreLock.NAME).unlink()
            _write_lock(store, pid=os.getpid(), host="elsewhere.example", token="theirs")

    with pytest.raises(IonShepherdError, match=r"lock was taken over \(pid \d+ on host elsewhere.example"):
        S.run_sweep_serial(sw, store, progress=False, on_batch=steal)
    assert json.loads((store / StoreLock.NAME).read_text())["token"] == "theirs"
    assert len(S.SweepStore(store).done_ids()) == 4  # the batch written before is kept


def test_a_refused_fresh_store_leaves_nothing_behind(tmp_path, monkeypatch):
    """The lock lost to another run at the last instant: the folders this run made are removed again."""
    def busy(self, log=None):
        raise IonShepherdError(f"{self.store}: another sweep (pid 1 on host x, started y) is writing this store")

    monkeypatch.setattr(StoreLock, "acquire", busy)
    with pytest.raises(IonShepherdError, match="another sweep"):
        S.run_sweep_serial(_attitude(4), tmp_path / "a" / "b" / "st", progress=False)
    assert list(tmp_path.iterdir()) == []


def test_a_fresh_run_takes_over_a_folder_left_by_a_run_killed_at_its_start(tmp_path):
    """Killed after it locked the new folder but before it wrote _sweep.json: the folder holds only the
    marker and a stale lock; a fresh run (not --resume: there is no sweep to resume) takes it over."""
    store = tmp_path / "st"
    store.mkdir()
    (store / ".ionshepherd-output").write_text("x")
    _write_lock(store, pid=_dead_pid())
    logs: list[str] = []
    rep = S.run_sweep_serial(_attitude(4, batch_size=8), store, progress=False, log=logs.append)
    assert rep.n_run == 16 and len([m for m in logs if "stale lock" in m]) == 1
    with pytest.raises(IonShepherdError, match="holds no sweep to resume"):
        S.run_sweep_serial(_attitude(4), tmp_path / "empty", resume=True, progress=False)
    assert not (tmp_path / "empty").exists()


def test_dask_the_client_holds_the_lock(tmp_path, monkeypatch):
    """On Dask the client writes the parts, so its process holds the lock; a held store is refused before any
    cluster starts."""
    distributed = pytest.importorskip("distributed")
    sw = _attitude(4, batch_size=4)
    store = tmp_path / "st"
    S.run_sweep_serial(sw, store, progress=False)
    _write_lock(store, pid=os.getpid())

    def no_cluster(*a, **k):
        raise AssertionError("a cluster was started for a store another run holds")

    with monkeypatch.context() as m:
        m.setattr(distributed, "LocalCluster", no_cluster)
        with pytest.raises(IonShepherdError, match="another sweep"):
            S.run_sweep(sw, store, workers=2, resume=True, progress=False)
    (store / StoreLock.NAME).unlink()

    # a threaded in-process cluster: quick to start, and the client's pid is this one
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0") as cl, \
            distributed.Client(cl) as client:
        pids = []
        st2 = tmp_path / "dask"
        S.run_sweep(sw, st2, client=client, progress=False,
                    on_batch=lambda k, n: pids.append(json.loads((st2 / StoreLock.NAME).read_text())["pid"]))
    assert pids and set(pids) == {os.getpid()}
    assert not (st2 / StoreLock.NAME).exists()
    _assert_same_frames(_frame(st2), _frame(store))


def test_readers_keep_one_row_per_case(tmp_path, capsys):
    """Duplicates from wherever (two runs before stores had a lock; part files copied in): every reader keeps one
    row per case, and --resume reports them in one line."""
    sw = _attitude(4, batch_size=4)
    store = tmp_path / "st"
    S.run_sweep_serial(sw, store, progress=False)
    ref = _frame(store)
    for p in S.SweepStore(store).parts()[:2]:  # 8 cases written a second time
        shutil.copy(p, p.with_name(p.name.replace(".parquet", "") + "-copy.parquet"))
    st = S.SweepStore(store)
    assert len(st.case_ids()) == 24 and st.n_duplicates() == 8 and st.done_ids() == set(range(16))
    _assert_same_frames(_frame(store), ref)
    df = st.read(columns=["force_N"])  # columns without case_id: still one row per case
    assert list(df["case_id"]) == list(range(16)) and list(df.columns) == ["case_id", "force_N"]
    man, rows = S.read_store(store)
    assert list(rows["case_id"]) == list(range(16))
    logs: list[str] = []
    rep = S.run_sweep_serial(sw, store, resume=True, progress=False, log=logs.append)
    assert rep.n_run == 0 and rep.n_skipped == 16
    assert len([m for m in logs if "8 rows repeat a case" in m]) == 1
    from ionshepherd.commands.sweep import summary_plots
    pngs = summary_plots(store, tmp_path / "plots", quantities=["intercepted_fraction"], x="pose.krylov_deg[1]")
    assert pngs and all(p.exists() for p in pngs)
