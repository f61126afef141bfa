"""Bad destinations, bad input files and OS failures, for every command that writes (issue 12).

Issue 12 found tracebacks (exit 1) in every command that writes when the folder is read-only, the
disk full, a name too long, a folder stands where a file is expected (or the reverse), a
``_sweep.json`` is damaged; a FIFO as the scenario blocked for ever; ``campaign --checkpoint
scenario.toml`` advised ``--overwrite``, which destroyed the scenario; a failed ``sweep-plot`` left
``STORE/plots/``.  Each case below runs :func:`ionshepherd.cli.main` in-process and asserts: exit
code 2, exactly one line on stderr, the line naming the path (or the key) at fault, and the work
folder exactly as before (nothing new left behind, nothing the user had changed).

Faults the tests cannot make for real are simulated at the system call: a read-only folder (root
ignores permissions: ``os.open``/``os.mkdir`` then raise ``EACCES`` inside it, as the kernel would
for another user) and a full disk (``os.replace`` raises ``ENOSPC`` at its N-th call, without a file
name, as a failing ``write`` does).
"""

from __future__ import annotations

import errno
import os
import shutil
import signal
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from ionshepherd.cli import error_line, main

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"

LONG = "n" * 300  # one name component of 300 bytes: beyond NAME_MAX (255) of every common file system

SWEEP = """
[sweep]
scenario = "force.toml"
command = "force"
outputs = ["force_N", "intercepted_fraction"]
batch_size = 6

[scenario.target]
segments = 16

[[parameter]]
key = "pose.krylov_deg[1]"
arange = [0, 360, 60]

[[parameter]]
key = "pose.krylov_deg[2]"
arange = [0, 180, 90]
"""


def _inputs(folder: Path) -> None:
    """The scenarios the cases use, in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(EX / "seed001_cylinder.toml", folder / "force.toml")
    shutil.copy(EX / "seed000_compensator.toml", folder / "budget.toml")
    shutil.copy(EX / "seed001_camera.toml", folder / "camera.toml")
    shutil.copy(EX / "seed000_relative.toml", folder / "simulate.toml")
    text = (EX / "seed000_campaign.toml").read_text()
    text = "\n".join(line for line in text.splitlines() if not line.startswith("windows_km"))  # no resolved windows
    (folder / "campaign.toml").write_text(text + "\n")
    (folder / "sweep.toml").write_text(SWEEP)


@pytest.fixture(scope="module")
def store_template(tmp_path_factory) -> Path:
    """A small finished sweep store (12 cases), copied into each case that needs one."""
    base = tmp_path_factory.mktemp("store")
    _inputs(base)
    assert main(["sweep", str(base / "sweep.toml"), "--workers", "0", "--out", str(base / "store"),
                 "--no-progress"]) == 0
    return base / "store"


# --- faults ----------------------------------------------------------------------------------------------


def _read_only(monkeypatch, folder: Path) -> None:
    """Make the (chmod 0555) ``folder`` read-only for real: when the process ignores permissions
    (root), the system calls that create a file or a folder in it raise EACCES as the kernel would."""
    probe = folder / ".can-write"
    try:
        probe.touch()
    except PermissionError:
        return  # a real read-only folder
    probe.unlink()
    inside = os.path.abspath(folder) + os.sep
    real_open, real_mkdir = os.open, os.mkdir

    def _in(p) -> bool:
        return os.path.abspath(os.fsdecode(p)).startswith(inside)

    def fake_open(p, flags, mode=0o777, *, dir_fd=None):
        if flags & (os.O_CREAT | os.O_WRONLY | os.O_RDWR) and _in(p):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), os.fsdecode(p))
        return real_open(p, flags, mode, dir_fd=dir_fd)

    def fake_mkdir(p, mode=0o777, *, dir_fd=None):
        if _in(p):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), os.fsdecode(p))
        return real_mkdir(p, mode, dir_fd=dir_fd)

    monkeypatch.setattr(os, "open", fake_open)
    monkeypatch.setattr(os, "mkdir", fake_mkdir)


def _disk_full_at(monkeypatch, n: int) -> None:
    """The ``n``-th :func:`os.replace` from now on (1 = the first) fails with ENOSPC, without a file
    name (as a failing ``write`` reports it); the earlier ones succeed."""
    real = os.replace
    calls = {"n": 0}

    def fake(src, dst, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] >= n:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "replace", fake)


def _tree(root: Path) -> dict[str, bytes | str]:
    """Every entry under ``root``: a regular file's bytes, else its kind (a FIFO is never opened)."""
    out: dict[str, bytes | str] = {}
    for dirpath, dirs, files in os.walk(root):
        for name in dirs + files:
            p = Path(dirpath) / name
            rel = str(p.relative_to(root))
            if p.is_symlink():
                out[rel] = "link"
            elif p.is_dir():
                out[rel] = "dir"
            elif p.is_fifo():
                out[rel] = "fifo"
            else:
                out[rel] = p.read_bytes()
    return out


# --- the cases ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """``argv`` and ``names`` with ``{T}`` for the work folder; ``prepare(T, monkeypatch)`` makes the
    user's files (snapshotted) and ``fault(T, monkeypatch)`` the fault (after the snapshot)."""

    id: str
    argv: list[str]
    names: str
    prepare: Callable | None = None
    fault: Callable | None = None
    absent: str | None = None  # also the line must not contain this
    store: bool = False  # copy the sweep store to {T}/store first
    fifo: bool = False  # run with a time limit (a FIFO must not block)


def _file(rel: str):
    def prep(t: Path, mp) -> None:
        (t / rel).write_text("the user's file\n")
    return prep


def _folder(rel: str):
    def prep(t: Path, mp) -> None:
        (t / rel).mkdir(parents=True)
        (t / rel / "notes.txt").write_text("the user's notes\n")
    return prep


def _fifo(rel: str):
    def prep(t: Path, mp) -> None:
        os.mkfifo(t / rel)
    return prep


def _ro_folder(rel: str):
    def prep(t: Path, mp) -> None:
        (t / rel).mkdir()
        (t / rel).chmod(0o555)
    return prep


def _ro(rel: str):
    return lambda t, mp: _read_only(mp, t / rel)


def _full(n: int):
    return lambda t, mp: _disk_full_at(mp, n)


def _write(rel: str, data: bytes):
    def prep(t: Path, mp) -> None:
        (t / rel).write_bytes(data)
    return prep


def _truncated_npz(rel: str):
    def prep(t: Path, mp) -> None:
        with open(t / rel, "wb") as fh:
            np.savez(fh, a=np.arange(1000.0), _scenario_sha256=np.array("x"))
        data = (t / rel).read_bytes()
        (t / rel).write_bytes(data[: len(data) // 2])  # a copy cut off half-way
    return prep


def _reused_plots(rel: str):
    """An output folder of an earlier run (with the marker) holding an unrelated figure."""
    def prep(t: Path, mp) -> None:
        (t / rel).mkdir()
        (t / rel / ".ionshepherd-output").write_text("This folder is written by ionshepherd; its files may be replaced.\n")
        (t / rel / "old.png").write_bytes(b"an earlier figure")
    return prep


def _both(*fns):
    def prep(t: Path, mp) -> None:
        for f in fns:
            f(t, mp)
    return prep


IN = "{T}/in"
CASES = [
    # render -o
    Case("render-name-too-long", ["render", f"{IN}/camera.toml", "-o", "{T}/" + LONG + ".png"], LONG),
    Case("render-under-a-file", ["render", f"{IN}/camera.toml", "-o", "{T}/f/photo.png"], "{T}/f",
         prepare=_file("f")),
    Case("render-onto-a-folder", ["render", f"{IN}/camera.toml", "-o", "{T}/d.png", "--overwrite"], "{T}/d.png",
         prepare=_folder("d.png")),
    Case("render-onto-a-fifo", ["render", f"{IN}/camera.toml", "-o", "{T}/p.png", "--overwrite"], "{T}/p.png",
         prepare=_fifo("p.png"), fifo=True),
    Case("render-read-only", ["render", f"{IN}/camera.toml", "-o", "{T}/ro/photo.png"], "{T}/ro/photo.png",
         prepare=_ro_folder("ro"), fault=_ro("ro")),
    Case("render-disk-full", ["render", f"{IN}/camera.toml", "-o", "{T}/new/photo.png"], "{T}/new/photo.png",
         fault=_full(1)),
    # force --plot, and the force's inputs
    Case("force-plot-under-a-file", ["force", f"{IN}/force.toml", "--plot", "{T}/f/force.png"], "{T}/f",
         prepare=_file("f")),
    Case("force-plot-read-only", ["force", f"{IN}/force.toml", "--plot", "{T}/ro/force.png"], "{T}/ro/force.png",
         prepare=_ro_folder("ro"), fault=_ro("ro")),
    Case("force-plot-disk-full", ["force", f"{IN}/force.toml", "--plot", "{T}/force.png"], "{T}/force.png",
         fault=_full(1)),
    Case("force-scenario-fifo", ["force", "{T}/fifo.toml"], "{T}/fifo.toml", prepare=_fifo("fifo.toml"), fifo=True),
    Case("force-scenario-folder", ["force", "{T}/in"], "{T}/in"),
    Case("force-scenario-device", ["force", "/dev/null"], "/dev/null"),
    Case("force-image-fifo", ["force", f"{IN}/camera.toml", "--image", "{T}/photo.png"], "{T}/photo.png",
         prepare=_fifo("photo.png"), fifo=True),
    # budget / simulate --plot DIR
    Case("budget-plot-is-a-file", ["budget", f"{IN}/budget.toml", "--plot", "{T}/f"], "{T}/f", prepare=_file("f")),
    Case("budget-plot-name-too-long", ["budget", f"{IN}/budget.toml", "--plot", "{T}/" + LONG], LONG),
    Case("budget-plot-read-only", ["budget", f"{IN}/budget.toml", "--plot", "{T}/ro/plots"], "{T}/ro/plots",
         prepare=_ro_folder("ro"), fault=_ro("ro")),
    Case("budget-plot-disk-full", ["budget", f"{IN}/budget.toml", "--plot", "{T}/plots"], "{T}/plots",
         fault=_full(3)),  # the marker and one figure are written, the second figure fails
    Case("budget-plot-disk-full-reused-folder", ["budget", f"{IN}/budget.toml", "--plot", "{T}/plots"], "{T}/plots",
         prepare=_reused_plots("plots"), fault=_full(3)),
    Case("simulate-plot-under-a-file", ["simulate", f"{IN}/simulate.toml", "--plot", "{T}/f/plots"], "{T}/f",
         prepare=_file("f")),
    Case("simulate-scenario-fifo", ["simulate", "{T}/fifo.toml"], "{T}/fifo.toml", prepare=_fifo("fifo.toml"),
         fifo=True),
    # campaign --checkpoint, --resume, --plot
    Case("campaign-checkpoint-over-scenario", ["campaign", f"{IN}/campaign.toml", "--checkpoint", f"{IN}/campaign.toml"],
         f"{IN}/campaign.toml", absent="--overwrite"),
    Case("campaign-checkpoint-over-scenario-overwrite",
         ["campaign", f"{IN}/campaign.toml", "--checkpoint", f"{IN}/campaign.toml", "--overwrite"],
         f"{IN}/campaign.toml", absent="--overwrite"),
    Case("campaign-checkpoint-over-other-file", ["campaign", f"{IN}/campaign.toml", "--checkpoint", "{T}/c.npz",
                                                  "--overwrite"], "{T}/c.npz",
         prepare=_write("c.npz", b"PK\x03\x04 a zip that is not a checkpoint"), absent="--overwrite"),
    Case("campaign-checkpoint-folder", ["campaign", f"{IN}/campaign.toml", "--checkpoint", "{T}/d"], "{T}/d",
         prepare=_folder("d")),
    Case("campaign-checkpoint-under-a-file", ["campaign", f"{IN}/campaign.toml", "--checkpoint", "{T}/f/c.npz"],
         "{T}/f", prepare=_file("f")),
    Case("campaign-checkpoint-name-too-long", ["campaign", f"{IN}/campaign.toml", "--checkpoint",
                                               "{T}/" + LONG + ".npz"], LONG),
    Case("campaign-checkpoint-disk-full", ["campaign", f"{IN}/campaign.toml", "--checkpoint", "{T}/c.npz"],
         "{T}/c.npz", fault=_full(1)),
    Case("campaign-resume-garbage", ["campaign", f"{IN}/campaign.toml", "--checkpoint", "{T}/c.npz", "--resume"],
         "{T}/c.npz", prepare=_write("c.npz", b"not a checkpoint at all")),
    Case("campaign-resume-truncated", ["campaign", f"{IN}/campaign.toml", "--checkpoint", "{T}/c.npz", "--resume"],
         "{T}/c.npz", prepare=_truncated_npz("c.npz")),
    Case("campaign-resume-fifo", ["campaign", f"{IN}/campaign.toml", "--checkpoint", "{T}/c.npz", "--resume"],
         "{T}/c.npz", prepare=_fifo("c.npz"), fifo=True),
    Case("campaign-plot-read-only", ["campaign", f"{IN}/campaign.toml", "--plot", "{T}/ro/plots"], "{T}/ro/plots",
         prepare=_ro_folder("ro"), fault=_ro("ro")),
    # sweep --out/--plot, sweep --resume and sweep-plot on a damaged store
    Case("sweep-resume-damaged-manifest", ["sweep", f"{IN}/sweep.toml", "--workers", "0", "--out", "{T}/store",
                                           "--resume", "--no-progress"], "{T}/store/_sweep.json",
         prepare=_write("store/_sweep.json", b'{"name": "s", "parameters": [{"key": '), store=True),
    Case("sweep-plot-under-a-file", ["sweep", f"{IN}/sweep.toml", "--workers", "0", "--out", "{T}/new",
                                     "--plot", "{T}/f/plots", "--no-progress"], "{T}/f", prepare=_file("f")),
    Case("sweep-out-under-a-file", ["sweep", f"{IN}/sweep.toml", "--workers", "0", "--out", "{T}/f/store",
                                    "--no-progress"], "{T}/f", prepare=_file("f")),
    Case("sweep-file-fifo", ["sweep", "{T}/fifo.toml", "--workers", "0", "--out", "{T}/new"], "{T}/fifo.toml",
         prepare=_fifo("fifo.toml"), fifo=True),
    Case("sweep-plot-damaged-manifest", ["sweep-plot", "{T}/store"], "{T}/store/_sweep.json",
         prepare=_write("store/_sweep.json", b"\x00\x01 garbage"), store=True),
    Case("sweep-plot-bad-key-leaves-no-plots", ["sweep-plot", "{T}/store", "--x", "nope"], "nope", store=True),
    Case("sweep-plot-name-too-long", ["sweep-plot", "{T}/store", "--out", "{T}/" + LONG], LONG, store=True),
    Case("sweep-plot-disk-full", ["sweep-plot", "{T}/store"], "{T}/store_plots", store=True, fault=_full(2)),
    # reproduce --out, examples DIR
    Case("reproduce-out-under-a-file", ["reproduce", "--quick", "--only", "seed001", "--out", "{T}/f/rep"], "{T}/f",
         prepare=_file("f")),
    Case("reproduce-out-users-folder", ["reproduce", "--quick", "--only", "seed001", "--out", "{T}/mine"], "{T}/mine",
         prepare=_folder("mine")),
    Case("examples-into-a-file", ["examples", "{T}/f"], "{T}/f", prepare=_file("f")),
    Case("examples-read-only", ["examples", "{T}/ro/ex"], "{T}/ro/ex", prepare=_ro_folder("ro"), fault=_ro("ro")),
    Case("examples-name-too-long", ["examples", "{T}/" + LONG], LONG),
    Case("examples-disk-full", ["examples", "{T}/ex"], "{T}/ex", fault=_full(4)),
]


def _run_with_limit(argv: list[str], fifos: list[Path], limit_s: float = 60.0) -> int:
    """``main(argv)`` in a thread; if it has not returned within ``limit_s`` (blocked on a FIFO), the
    FIFOs are opened for writing to release it and the test fails."""
    result: dict = {}

    def target() -> None:
        try:
            result["code"] = main(argv)
        except BaseException as exc:  # pragma: no cover - reported below
            result["exc"] = exc

    th = threading.Thread(target=target, daemon=True)
    th.start()
    th.join(limit_s)
    if th.is_alive():  # pragma: no cover - the bug this guards against
        for f in fifos:
            with open(f, "wb"):
                pass
        th.join(10)
        pytest.fail(f"{argv[0]} blocked on a FIFO for more than {limit_s} s")
    if "exc" in result:  # pragma: no cover
        raise result["exc"]
    return result["code"]


def test_there_are_enough_cases():
    assert len(CASES) >= 25  # the brief: a table of at least 25 bad outputs and OS failures


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_output(case: Case, tmp_path, capsys, monkeypatch, store_template):
    t = tmp_path
    monkeypatch.chdir(t)  # a stray write into the working folder would show in the tree too
    _inputs(t / "in")
    if case.store:
        shutil.copytree(store_template, t / "store")
    if case.prepare:
        case.prepare(t, monkeypatch)
    before = _tree(t)
    if case.fault:
        case.fault(t, monkeypatch)
    argv = [a.replace("{T}", str(t)) for a in case.argv]
    try:
        if case.fifo:
            code = _run_with_limit(argv, [p for p in t.rglob("*") if p.is_fifo()])
        else:
            code = main(argv)
    finally:
        monkeypatch.undo()  # the real os.open/os.replace back before the checks
        for p in t.rglob("*"):  # let pytest remove the read-only folder
            if p.is_dir() and not p.is_symlink():
                p.chmod(0o755)
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert code == 2, err
    assert len(lines) == 1, err  # exactly one line, no traceback
    assert lines[0].startswith(f"ionshepherd {argv[0]}: error: "), err
    assert case.names.replace("{T}", str(t)) in lines[0], err
    if case.absent:
        assert case.absent not in lines[0], err
    assert _tree(t) == before  # nothing new left behind, nothing of the user's changed


# --- the rest of issue 12's OS and output work ----------------------------------------------------------------


def test_debug_keeps_the_traceback(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    argv = ["render", str(EX / "seed001_camera.toml"), "-o", str(tmp_path / "f" / "photo.png")]
    assert main(argv) == 2
    with pytest.raises(NotADirectoryError):  # --debug before the command (a global flag) ...
        main(["--debug", *argv])
    with pytest.raises(NotADirectoryError):  # ... or after it
        main([*argv, "--debug"])


def test_error_line_names_the_paths():
    e = OSError(errno.EXDEV, "Invalid cross-device link", "a.tmp", None, "b.png")
    assert error_line(e) == "a.tmp -> b.png: Invalid cross-device link (fix: check the path and the folder it is in)"
    e = PermissionError(errno.EACCES, "Permission denied", "out/x.png")
    assert error_line(e).startswith("out/x.png: Permission denied (fix: check the permissions")
    assert error_line(FileExistsError("x.png: exists; refusing to overwrite it")) == \
        "x.png: exists; refusing to overwrite it"


def _campaign(tmp_path: Path) -> Path:
    _inputs(tmp_path / "in")
    return tmp_path / "in" / "campaign.toml"


def test_sigterm_writes_a_checkpoint_and_resumes_bit_for_bit(tmp_path, capsys, monkeypatch):
    """SIGTERM is handled as Ctrl-C: the last finished segment is checkpointed, exit 143; --resume then
    ends exactly where an uninterrupted run does (the signal is raised in the main thread by the
    third segment, so the handler is certainly installed)."""
    import json

    from ionshepherd.commands import campaign as campaign_command
    from ionshepherd.mission.campaign import integrate

    sc = _campaign(tmp_path)
    assert main(["campaign", str(sc), "--json"]) == 0
    full = json.loads(capsys.readouterr().out)
    real = integrate._segment
    calls = {"n": 0}

    def segment(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            signal.raise_signal(signal.SIGTERM)
        return real(*args, **kwargs)

    monkeypatch.setattr(integrate, "_segment", segment)
    ck = tmp_path / "c.npz"
    assert main(["campaign", str(sc), "--checkpoint", str(ck), "--json"]) == 143
    err = capsys.readouterr().err
    assert "checkpoint of segment 2 written" in err and "terminated" in err
    assert signal.getsignal(signal.SIGTERM) is not campaign_command._raise_terminated  # removed again
    monkeypatch.setattr(integrate, "_segment", real)
    assert main(["campaign", str(sc), "--checkpoint", str(ck), "--resume", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == full  # bit for bit: JSON floats are exact


def test_resumed_progress_bar_counts_only_this_run(tmp_path, capsys, monkeypatch):
    """The bar of a resumed campaign starts at the descent already done (tqdm's ``initial``), so its
    rate and ETA use only this run's descent and time."""
    import tqdm

    from ionshepherd.io.checkpoint import read_checkpoint, scenario_hash
    from ionshepherd.io.scenario import load_scenario

    sc = _campaign(tmp_path)
    ck = tmp_path / "c.npz"
    assert main(["campaign", str(sc), "--checkpoint", str(ck), "--max-segments", "20"]) == 3
    seen = []
    real = tqdm.tqdm

    def recording(*args, **kwargs):
        seen.append(kwargs.get("initial", 0))
        return real(*args, **kwargs)

    monkeypatch.setattr(tqdm, "tqdm", recording)
    state = read_checkpoint(ck, scenario_hash(load_scenario(sc), "averaged"))
    start_km = 640.0  # [orbit] start_altitude_km of seed000_campaign.toml
    done = round(start_km - state.history["altitude_m"][-1] / 1e3, 1)
    assert done > 0
    assert main(["campaign", str(sc), "--checkpoint", str(ck), "--resume", "--max-segments", "1"]) == 3
    assert main(["campaign", str(sc), "--max-segments", "1"]) == 3
    assert seen == [pytest.approx(done, abs=0.051), 0.0]  # rounded to the bar's 0.1 km


def test_sigterm_in_a_subprocess_ends_with_143(tmp_path):
    """The real signal from outside: a resolved campaign (minutes) killed with SIGTERM once its first
    checkpoint exists ends with 143 and a newer checkpoint, not a traceback."""
    import subprocess
    import sys
    import time

    sc = _campaign(tmp_path)
    text = sc.read_text().replace('mode = "averaged"', 'mode = "resolved"')
    sc.write_text(text)
    ck = tmp_path / "c.npz"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.Popen([sys.executable, "-m", "ionshepherd", "campaign", str(sc), "--checkpoint", str(ck),
                             "--checkpoint-every", "0.1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    t0 = time.monotonic()
    while not ck.exists() and proc.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.05)
    assert proc.poll() is None, "the campaign ended before it could be terminated"
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err.decode()
    text = err.decode()
    assert "Traceback" not in text and "terminated" in text and "checkpoint of segment" in text
    assert ck.exists()


def test_running_out_of_memory_is_one_line(monkeypatch, capsys):
    """A MemoryError past the size budget's estimates ends as one line with exit 2, not a traceback."""
    import dataclasses

    from ionshepherd import cli, registry

    def boom(*a, **k):
        raise MemoryError

    monkeypatch.setitem(registry.COMMANDS, "budget", dataclasses.replace(registry.COMMANDS["budget"], run=boom))
    code = cli.main(["budget", str(EX / "seed000_compensator.toml")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "ran out of memory" in err[0] and "IONSHEPHERD_MEMORY_LIMIT" in err[0]


def test_a_checkpoint_that_cannot_be_written_at_the_end_keeps_the_printed_result(tmp_path, capsys, monkeypatch):
    """The disk fills during the campaign: the last checkpoint fails, but the finished campaign's result
    is printed (it is not thrown away) and the failure is the one error line (exit 2)."""
    import json

    import ionshepherd.commands.campaign as C

    def full(path, state, digest):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(C, "write_checkpoint", full)
    scen = EX / "seed000_campaign.toml"
    code = main(["campaign", str(scen), "--checkpoint", str(tmp_path / "c.npz"), "--json"])
    out, err = capsys.readouterr()
    assert code == 2
    assert json.loads(out)["complete"] is True
    assert "No space left on device" in err and err.strip().count("\n") == 0
