"""Wall time and peak memory of a full ``ionshepherd reproduce`` (issue 16), and the start-up of the CLI.

    .venv/bin/python benchmarks/bench_reproduce.py [--quick]

Each run is a subprocess, so the figures are what a user sees.  The report's parts run in worker
processes (``reproduce --workers``, default the CPUs up to 4), which ``getrusage(RUSAGE_CHILDREN)`` does
not see (the forkserver's children are not ours): the peak memory is sampled every 50 ms as the sum of
the resident sets of the command and all its descendants (``/proc``), and as the sum of their
proportional set sizes (shared pages counted once: the memory the report occupies, which issue 16
bounds to 1 GB).
The command's own per-job lines (wall, CPU, peak RSS of each job) are printed too, and the CPU of all
jobs summed.  ``--quick`` runs ``reproduce --quick`` instead of the whole report; ``--workers N`` passes
N on (1: the serial report, for the ratio).
Start-up: ``ionshepherd --version`` and ``ionshepherd force`` on the seed's cylinder (one pose), best of
five, against ``python -c pass`` in the same run (the interpreter's own start, the floor).  They run
as an installed package runs, with its bytecode (pip compiles it at install): ``PYTHONDONTWRITEBYTECODE``
is dropped and the bytecode goes to ``out/benchmarks/pycache`` (``PYTHONPYCACHEPREFIX``, written by a
first run that is not counted).  ``force_one_pose_from_source_s`` is the same run with
``PYTHONDONTWRITEBYTECODE=1`` and no bytecode, compiling every module from source (this sandbox sets
that variable: about 45 ms more).
Nothing here is asserted.  The machine is shared: print ``/proc/loadavg`` beside the figures.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SRC = HERE.parent / "src"
EXAMPLE = SRC / "ionshepherd" / "examples" / "seed001_cylinder.toml"


def _env(bytecode: bool = True) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    if bytecode:  # as an installed package: its modules compiled once, not at every start
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(HERE.parent / "out" / "benchmarks" / "pycache")
    else:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        env.pop("PYTHONPYCACHEPREFIX", None)
    return env


def _run(args: list[str], bytecode: bool = True) -> tuple[float, float]:
    """(wall s, peak RSS of the child in MB) of one subprocess run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    subprocess.run(args, env=_env(bytecode), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss  # max over the children so far, KB
    return wall, (peak if peak > before else float("nan")) / 1024.0


def startup(repeat: int = 5) -> dict:
    py = sys.executable
    cli = [py, "-m", "ionshepherd"]
    force = cli + ["force", str(EXAMPLE), "--json"]
    _run(force)  # writes the bytecode (not counted)
    res = {}
    for name, args in (("python_pass_s", [py, "-c", "pass"]), ("version_s", cli + ["--version"]),
                       ("force_one_pose_s", force)):
        res[name] = min(_run(args)[0] for _ in range(repeat))
    res["force_one_pose_from_source_s"] = min(_run(force, bytecode=False)[0] for _ in range(repeat))
    return res


def _pss_kb(pid: int) -> int:
    """Proportional set size of ``pid``, KB: its resident pages, each shared page divided among its sharers."""
    try:
        for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
            if line.startswith("Pss:"):
                return int(line.split()[1])
    except (OSError, ValueError):
        pass
    return 0


def _tree_rss_kb(root: int) -> tuple[int, int]:
    """Sums of the resident sets and of the proportional set sizes of ``root`` and all its descendants, KB
    (Linux /proc).  The jobs are forked from a fork server that imported the parts: their shared pages
    count in every RSS but once in the PSS sum, which is the memory the report occupies."""
    children: dict[int, list[int]] = {}
    rss: dict[int, int] = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            ppid, pages = int(fields[1]), int(fields[21])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(ppid, []).append(int(d.name))
        rss[int(d.name)] = pages * (os.sysconf("SC_PAGE_SIZE") // 1024)
    total, pss, todo = 0, 0, [root]
    while todo:
        p = todo.pop()
        total += rss.get(p, 0)
        pss += _pss_kb(p)
        todo.extend(children.get(p, []))
    return total, pss


def reproduce(quick: bool, workers: int | None = None, out: str | None = None) -> dict:
    """One ``reproduce`` run (into ``out``, kept, or a temporary folder): wall, summed peak RSS, job lines."""
    with tempfile.TemporaryDirectory() as d:
        args = [sys.executable, "-m", "ionshepherd", "reproduce", "--out", out or str(Path(d) / "out")]
        args += (["--quick"] if quick else []) + ([] if workers is None else ["--workers", str(workers)])
        err = Path(d) / "stderr.txt"
        with open(err, "w") as fh:
            t0 = time.perf_counter()
            proc = subprocess.Popen(args, env=_env(), stdout=subprocess.DEVNULL, stderr=fh)
            peak = peak_pss = 0
            while proc.poll() is None:
                rss, pss = _tree_rss_kb(proc.pid)
                peak, peak_pss = max(peak, rss), max(peak_pss, pss)
                time.sleep(0.05)
            wall = time.perf_counter() - t0
        lines = err.read_text().splitlines()
        if proc.returncode:
            raise SystemExit("reproduce failed:\n" + "\n".join(lines[-5:]))
    res = {"reproduce_quick" if quick else "reproduce_full": True, "reproduce_workers": workers or "default",
           "reproduce_wall_s": wall, "reproduce_peak_rss_sum_MB": peak / 1024.0,
           "reproduce_peak_pss_sum_MB": peak_pss / 1024.0,
           "reproduce_jobs_cpu_s": sum(float(m.group(1)) for m in map(_JOB_CPU.search, lines) if m)}
    res["jobs"] = [ln.removeprefix("reproduce: ") for ln in lines if ln.startswith("reproduce: ")]
    return res


_JOB_CPU = re.compile(r"\(CPU ([0-9.]+) s")


def run(quick: bool, workers: int | None = None) -> dict:
    res = {"loadavg": Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else "?"}
    res.update(startup(3 if quick else 5))
    res.update(reproduce(quick, workers))
    res["loadavg_after"] = Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else "?"
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--startup-only", action="store_true")
    ap.add_argument("--workers", type=int, default=None, help="reproduce --workers N (default: the command's)")
    a = ap.parse_args(argv)
    res = startup() if a.startup_only else run(a.quick, a.workers)
    for k, v in res.items():
        if k == "jobs":
            print("per job (wall, CPU, peak RSS of its worker):")
            print("\n".join("    " + ln for ln in v))
        else:
            print(f"{k:28s} {v:.4g}" if isinstance(v, float) else f"{k:28s} {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
