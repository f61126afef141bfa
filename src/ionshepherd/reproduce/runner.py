"""Build the report's parts, in this process or in worker processes (issue 16: the whole report in a minute).

A part is a module under :mod:`ionshepherd.reproduce` with ``build(out_dir, quick)`` returning its
report sections.  A part whose studies are independent of each other names them in :data:`PART_JOBS`:
functions ``f(out_dir, quick) -> list[ReportSection]`` of its module, whose sections
:func:`merge_sections` joins (a section with the title of an earlier one continues it), and its
``build`` is that merge of its jobs in order.  Each job draws its own random numbers from its own
fixed seed (or replays the draws before its own) and writes its own files, so the report is the same
to the last bit whether the jobs run one after the other (``workers=1``) or in parallel, in any order.
The parent of a parallel run imports no part (the job table is here), only the report's classes.

Parallel runs use a pool of worker processes: a ``forkserver`` imports the parts and their libraries
once (:mod:`._preload`), and each job runs in a fresh process forked from it (no inherited state, all
its memory returned when it ends).  The next job is the costliest one left whose memory fits beside
the running ones (:data:`JOB_COSTS`, as the command's per-job lines print them), so that the report
stays under :data:`MEMORY_BUDGET_MB` in total.
"""

from __future__ import annotations

import os
import resource
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

from ..io.interrupt import sigterm_as_interrupt as _sigterm_as_interrupt

__all__ = [
    "JOB_COSTS",
    "MEMORY_BUDGET_MB",
    "PARTS",
    "PART_JOBS",
    "Job",
    "build_parts",
    "default_workers",
    "merge_sections",
    "part_jobs",
    "part_module",
]

#: Report parts in report order, one module each under ``ionshepherd.reproduce``.
PARTS = ["seed001", "seed001_camera", "seed001_surface", "seed000_budget", "seed000_relative", "campaign",
         "closed_loop", "campaign_estimator"]

#: The independent jobs of the parts that have several, in report order (the others: ``build``).
PART_JOBS: dict[str, tuple[str, ...]] = {
    "seed001_camera": ("figure6", "study", "resolution", "distance"),
    "closed_loop": ("estimators", "tumbling", "detumbling", "coupled"),
    "campaign": ("bombardelli", "bombardelli_depletion", "seed000", "seed000_gravity", "seed000_weather", "windows"),
}

#: Peak resident memory of the whole report (all processes), MB: the scheduler keeps the sum of the
#: running jobs' peaks (:data:`JOB_COSTS`) below it.
MEMORY_BUDGET_MB = 1000.0

#: Resident memory of the imported parts, shared by the fork server and every job forked from it, MB.
SHARED_MB = 120.0

#: (part, job) -> (CPU s of the full report, memory the job adds over its start, MB), measured on the
#: 2-core reference machine (``ionshepherd reproduce`` prints both per job).  Only the order of the
#: jobs and which of them may run side by side follow from these; the numbers never do.
JOB_COSTS: dict[tuple[str, str], tuple[float, float]] = {
    ("closed_loop", "detumbling"): (18.0, 231.0),
    ("closed_loop", "coupled"): (18.0, 231.0),
    ("closed_loop", "estimators"): (12.0, 231.0),
    ("closed_loop", "tumbling"): (9.0, 231.0),
    ("seed001_surface", "build"): (16.0, 420.0),
    ("seed001_camera", "resolution"): (14.7, 421.0),
    ("seed001_camera", "study"): (6.7, 93.0),
    ("seed001_camera", "distance"): (6.3, 97.0),
    ("seed001_camera", "figure6"): (4.7, 208.0),
    ("seed001", "build"): (3.1, 260.0),
    ("campaign", "bombardelli"): (2.6, 45.0),
    ("campaign", "windows"): (2.4, 115.0),
    ("seed000_relative", "build"): (2.4, 96.0),
    ("campaign", "bombardelli_depletion"): (2.3, 41.0),
    ("campaign", "seed000_weather"): (2.2, 41.0),
    ("campaign", "seed000_gravity"): (2.0, 77.0),
    ("campaign", "seed000"): (1.7, 38.0),
    ("seed000_budget", "build"): (1.2, 24.0),
    ("campaign_estimator", "build"): (4.0, 150.0),
}
_DEFAULT_COST = (5.0, 300.0)


@dataclass(frozen=True)
class Job:
    """One independent piece of a part: ``part``'s function ``func(out_dir, quick)``."""

    part: str
    func: str

    @property
    def label(self) -> str:
        return self.part if self.func == "build" else f"{self.part}:{self.func}"

    @property
    def cost(self) -> tuple[float, float]:
        return JOB_COSTS.get((self.part, self.func), _DEFAULT_COST)


def part_module(name: str):
    """The module of part ``name`` (imported on first use: the parent of a parallel run imports none)."""
    from . import (
        campaign,
        campaign_estimator,
        closed_loop,
        seed000_budget,
        seed000_relative,
        seed001,
        seed001_camera,
        seed001_surface,
    )

    modules = {"seed001": seed001, "seed001_camera": seed001_camera, "seed001_surface": seed001_surface,
               "seed000_budget": seed000_budget, "seed000_relative": seed000_relative, "campaign": campaign,
               "closed_loop": closed_loop, "campaign_estimator": campaign_estimator}
    return modules[name]


def part_jobs(name: str) -> list[Job]:
    """The jobs of part ``name``: those of :data:`PART_JOBS`, else its whole ``build``."""
    return [Job(name, f) for f in PART_JOBS.get(name, ("build",))]


def merge_sections(pieces) -> list:
    """The sections of a part's jobs (lists of sections, in job order), a section that has the title of an
    earlier one appended to it (its comparisons, tables, figures and notes after the earlier ones')."""
    out, by_title = [], {}
    for piece in pieces:
        for sec in piece:
            first = by_title.get(sec.title)
            if first is None:
                by_title[sec.title] = sec
                out.append(sec)
                continue
            first.intro = first.intro or sec.intro
            for name in ("comparisons", "tables", "figures", "notes"):
                getattr(first, name).extend(getattr(sec, name))
    return out


def default_workers() -> int:
    """Worker processes by default: the CPUs this process may use, at most 4 (the report has ~4 heavy jobs)."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        n = os.cpu_count() or 1
    return max(1, min(n, 4))


def _peak_reset() -> bool:
    """Reset this process's peak resident set (Linux ``clear_refs`` 5), so that VmHWM is the next job's."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def _status_mb(key: str) -> float | None:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def run_job(job: Job, out_dir: Path, quick: bool):
    """Run one job here: ``(piece, wall s, CPU s, peak RSS MB of this process during the job, RSS MB at its start)``."""
    reset = _peak_reset()
    start = _status_mb("VmRSS") or 0.0
    t0, c0 = time.perf_counter(), time.process_time()
    piece = getattr(part_module(job.part), job.func)(Path(out_dir), quick)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    peak = (_status_mb("VmHWM") if reset else None) or resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return piece, wall, cpu, peak, start


def _order(jobs: list[Job]) -> list[Job]:
    return sorted(jobs, key=lambda j: -j.cost[0])


def build_parts(names: list[str], out_dir: Path, quick: bool, workers: int = 1,
                progress: Callable[[str], None] | None = None) -> list:
    """The report sections of parts ``names`` (in the order of :data:`PARTS`), built by ``workers`` processes.

    ``workers == 1`` builds everything in this process, one job after the other.  ``progress`` gets one
    line per finished job (its wall time, CPU time and peak memory).
    """
    names = [n for n in PARTS if n in set(names)]
    jobs = {n: part_jobs(n) for n in names}
    pieces: dict[Job, object] = {}

    def done(job, wall, cpu, peak, start):
        if progress is not None:
            progress(f"{job.label} done in {wall:.1f} s (CPU {cpu:.1f} s, peak RSS {peak:.0f} MB, "
                     f"{peak - start:+.0f} MB over its start)")

    todo = _order([j for n in names for j in jobs[n]])
    if workers <= 1 or len(todo) <= 1:
        for job in todo:
            pieces[job], *stats = run_job(job, out_dir, quick)
            done(job, *stats)
    else:
        _parallel(todo, out_dir, quick, workers, pieces, done)
    sections = []
    for n in names:
        sections.extend(merge_sections([pieces[j] for j in jobs[n]]))
    return sections


def _parallel(todo: list[Job], out_dir: Path, quick: bool, workers: int, pieces: dict, done) -> None:
    import multiprocessing

    ctx = multiprocessing.get_context("forkserver")
    # the parts are imported once, in the fork server; each job then runs in a fresh process forked
    # from it (max_tasks_per_child=1), which returns all its memory when the job ends: the report's
    # memory is the server's shared pages plus the running jobs' own (JOB_COSTS)
    ctx.set_forkserver_preload([__name__, f"{__package__}._preload"] + [f"{__package__}.{n}" for n in PARTS])
    running: dict = {}
    pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=ctx, max_tasks_per_child=1)
    with _sigterm_as_interrupt():
        _schedule(pool, todo, out_dir, quick, workers, pieces, done, running)


def _schedule(pool, todo, out_dir, quick, workers, pieces, done, running) -> None:
    try:
        while todo or running:
            used = SHARED_MB + sum(j.cost[1] for j in running.values())
            while todo and len(running) < workers:
                # the costliest job left that fits beside the running ones (or any, when none runs)
                fit = next((j for j in todo if not running or used + j.cost[1] <= MEMORY_BUDGET_MB), None)
                if fit is None:
                    break
                todo.remove(fit)
                running[pool.submit(run_job, fit, out_dir, quick)] = fit
                used += fit.cost[1]
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in finished:
                job = running.pop(fut)
                pieces[job], *stats = fut.result()
                done(job, *stats)
    except BaseException:
        for p in list((getattr(pool, "_processes", None) or {}).values()):  # a failure or Ctrl-C: stop the others now
            p.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
