"""Running a sweep: serially (:func:`run_sweep_serial`) or as Dask tasks (:func:`run_sweep_dask`).

Cases are evaluated in batches (:func:`ionshepherd.sweep.evaluate.evaluate_batch_table`, a pure
function of the sweep and the case ids, which is what a Dask task runs) and each batch is written
as one part file of the :class:`~ionshepherd.sweep.store.SweepStore`; ``resume=True`` runs only the
cases missing from the store.  The run holds the store's lock from the first look at it to its last
part file (:class:`~ionshepherd.sweep.lock.StoreLock`; on the Dask runner the client, which writes the
parts, holds it) and releases it on every way out: a normal end, an error, Ctrl-C and SIGTERM (turned
into KeyboardInterrupt while the sweep runs, unless the program has a SIGTERM handler of its own).
Dask is imported only by :func:`run_sweep_dask`; tqdm only for the progress bar.
"""

from __future__ import annotations

import os
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..errors import IonShepherdError
from ..io.interrupt import sigterm_as_interrupt as _sigterm_as_interrupt
from .cases import plan_batches
from .evaluate import STATUS_OK, check_base, error_text, evaluate_batch_table, output_error
from .spec import Sweep
from .store import SweepStore, finish_table

__all__ = ["SweepReport", "run_sweep", "run_sweep_serial", "run_sweep_dask"]


@dataclass
class SweepReport:
    """What a run did: cases in the sweep, already in the store, run now, failed; wall time.

    ``n_lost``: cases of batches that never came back (their workers died more often than the
    scheduler allows, ``distributed.scheduler.allowed-failures``, and ``retries`` resubmissions
    failed too); they are not in the store, and ``--resume`` runs them.
    """

    n_cases: int
    n_skipped: int
    n_run: int
    n_failed: int
    n_batches: int
    wall_s: float
    store: Path
    scheduler: str | None = None
    dashboard: str | None = None
    n_workers: int = 0
    first_error: str | None = None
    n_lost: int = 0

    def as_dict(self) -> dict:
        d = dict(self.__dict__)
        d["store"] = str(self.store)
        return d


def _timed_batch(sweep: Sweep, ids: list[int]):
    """What a task runs: the batch's table with its wall time and the worker's address (or "local")."""
    t0 = time.perf_counter()
    table = evaluate_batch_table(sweep, ids)
    worker = "local"
    try:
        from distributed import get_worker

        worker = get_worker().address
    except (ImportError, ValueError):
        pass
    return finish_table(sweep, table, time.perf_counter() - t0, worker)


def _batch_stats(table) -> tuple[int, int, str | None]:
    """(cases, failed, first error) of a batch table."""
    status = table.column("status").to_pylist()
    errs = table.column("error").to_pylist()
    bad = [e for s_, e in zip(status, errs) if s_ != STATUS_OK]
    return len(status), len(bad), (bad[0] if bad else None)


def run_sweep(sweep: Sweep, store: str | os.PathLike, *, scheduler: str | None = None, workers: int | None = None,
              resume: bool = False, progress: bool = True, on_batch: Callable[[int, int], None] | None = None,
              log: Callable[[str], None] | None = None, client: Any = None,
              connect_timeout: float = 10.0) -> SweepReport:
    """Run ``sweep`` into ``store``: serially when ``workers == 0``, else on Dask.

    Parameters
    ----------
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``); otherwise a local cluster of
        ``workers`` processes (default: the machine's cores) is started and closed.
    resume : bool
        Run only the cases the store lacks.
    on_batch : callable(batches_written, cases_written), optional
        Called after each part file is written (an exception raised here stops the sweep, as a kill would).
    client : distributed.Client, optional
        Use this client (tests); ``scheduler`` and ``workers`` are then ignored.
    connect_timeout : float
        Seconds to wait for ``scheduler`` to answer before giving up (nothing is written then).
    """
    if workers == 0 and scheduler is None and client is None:
        return run_sweep_serial(sweep, store, resume=resume, progress=progress, on_batch=on_batch, log=log)
    return run_sweep_dask(sweep, store, scheduler=scheduler, workers=workers, resume=resume, progress=progress,
                          on_batch=on_batch, log=log, client=client, connect_timeout=connect_timeout)


def _prepare(sweep: Sweep, store, resume: bool, log: Callable[[str], None] | None):
    """``(store, lock, case ids to run, cases already done)``; the caller releases the lock it gets."""
    st = SweepStore(store)
    lock = st.open_for(sweep, resume=resume, log=log)
    try:
        ids = st.case_ids() if resume else []
    except BaseException:
        lock.release()
        raise
    done = set(ids)
    if len(ids) > len(done) and log is not None:
        log(f"{st.path}: {len(ids) - len(done)} rows repeat a case already in the store (two runs wrote it at "
            "once, before stores had a lock); SweepStore.read and sweep-plot keep one row per case")
    todo = [i for i in range(sweep.n_cases) if i not in done]
    return st, lock, todo, len(done)


def _bar(total: int, initial: int, progress: bool):
    if not progress:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - optional extra
        return None
    return tqdm(total=total, initial=initial, unit="case", file=sys.stderr, dynamic_ncols=True, smoothing=0.1)


def run_sweep_serial(sweep: Sweep, store, *, resume: bool = False, progress: bool = True,
                     on_batch: Callable[[int, int], None] | None = None,
                     log: Callable[[str], None] | None = None) -> SweepReport:
    """The same batches and store as :func:`run_sweep_dask`, in this process (no Dask)."""
    with _sigterm_as_interrupt():
        return _run_serial(sweep, store, resume=resume, progress=progress, on_batch=on_batch, log=log)


#: More local Dask worker processes than this many per CPU are refused (each is a Python process of
#: 100-200 MB doing CPU-bound work: more than the CPUs only share them).
MAX_LOCAL_WORKERS_PER_CPU = 4


class _OutputStop(Exception):
    """The first batch failed on the sweep's outputs: stop the run (``error`` says why)."""

    def __init__(self, error: IonShepherdError):
        super().__init__(str(error))
        self.error = error


def _discard_if_fresh(st: SweepStore, fresh: bool) -> None:
    """Remove a store this run created and filled only with failed cases of a run that stopped."""
    if fresh:
        st.discard()


def _run_serial(sweep: Sweep, store, *, resume: bool, progress: bool, on_batch, log) -> SweepReport:
    t0 = time.perf_counter()
    check_base(sweep)
    fresh = SweepStore(store).manifest() is None
    st, lock, todo, skipped = _prepare(sweep, store, resume, log)
    batches = plan_batches(todo, sweep.effective_batch_size, 1)
    bar = None
    failed, first_err, written = 0, None, 0
    try:
        bar = _bar(sweep.n_cases, skipped, progress)
        for k, ids in enumerate(batches):
            table = _timed_batch(sweep, ids)
            lock.refresh()  # still this run's store (refused if another run took it over)
            st.write_batch(table)
            n, nbad, err = _batch_stats(table)
            stop = output_error(n, nbad, err) if k == 0 else None
            if stop is not None:
                lock.release()
                _discard_if_fresh(st, fresh)
                raise stop
            written += n
            failed += nbad
            first_err = first_err or err
            if bar is not None:
                bar.update(n)
            if on_batch is not None:
                on_batch(k + 1, written)
    finally:
        lock.release()
        if bar is not None:
            bar.close()
    return SweepReport(sweep.n_cases, skipped, written, failed, len(batches), time.perf_counter() - t0, st.path,
                       first_error=first_err)


def run_sweep_dask(sweep: Sweep, store, *, scheduler: str | None = None, workers: int | None = None,
                   resume: bool = False, progress: bool = True, on_batch: Callable[[int, int], None] | None = None,
                   log: Callable[[str], None] | None = None, client: Any = None,
                   connect_timeout: float = 10.0) -> SweepReport:
    """Run the sweep's missing batches as Dask tasks and write each batch as it completes.

    A local cluster (``distributed.LocalCluster``, one single-threaded worker process per core, or
    ``workers``) unless ``scheduler`` or ``client`` is given.  Tasks are submitted with
    ``retries = sweep.retries``; a worker that dies mid-task has its tasks rescheduled by the
    scheduler on the other workers (and on its restarted process).  The client gathers each
    batch's rows and writes the part file itself, so workers need no shared filesystem with it
    (only the base scenario's mesh files, if any).
    """
    try:
        import distributed
    except ImportError:  # pragma: no cover - depends on the install
        raise IonShepherdError("sweep on Dask needs dask and distributed: pip install 'ionshepherd[sweep]', "
                               "or run serially with --workers 0") from None

    with _sigterm_as_interrupt():
        return _run_dask(distributed, sweep, store, scheduler=scheduler, workers=workers, resume=resume,
                         progress=progress, on_batch=on_batch, log=log, client=client, connect_timeout=connect_timeout)


def _run_dask(distributed, sweep: Sweep, store, *, scheduler, workers, resume, progress, on_batch, log, client,
              connect_timeout) -> SweepReport:
    import logging

    log = log or (lambda s: None)
    t0 = time.perf_counter()
    st = SweepStore(store)
    st.check_target(resume=resume)  # before a cluster starts: a wrong --out, or a store another run holds, fails at once
    check_base(sweep)
    fresh = st.manifest() is None
    own_cluster = None
    own_client = None
    if client is None:
        if scheduler:
            try:
                own_client = client = distributed.Client(scheduler, timeout=f"{float(connect_timeout)}s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise IonShepherdError(
                    f"--scheduler {scheduler}: no Dask scheduler answered within {float(connect_timeout):g} s "
                    f"({type(exc).__name__}); start one (dask scheduler) and check the address, raise "
                    "--connect-timeout, or drop --scheduler to run on a local cluster") from None
        else:
            n = workers or os.cpu_count() or 1
            limit = max(8, MAX_LOCAL_WORKERS_PER_CPU * (os.cpu_count() or 1))
            if n > limit:
                raise IonShepherdError(f"--workers {n}: more local worker processes than {limit} ({MAX_LOCAL_WORKERS_PER_CPU} "
                                       f"per CPU, {os.cpu_count()} CPUs here; fix: --workers {os.cpu_count() or 1}, "
                                       "or --scheduler for a cluster)")
            # ":0": a free port for the dashboard / HTTP server (several sweeps may share a machine)
            own_cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                   dashboard_address=":0", silence_logs=logging.ERROR)
            own_client = client = distributed.Client(own_cluster)
    try:
        # the store (and its _sweep.json) is made, and its lock taken by this client, only once the cluster answers
        st, lock, todo, skipped = _prepare(sweep, store, resume, log)
        try:
            return _submit_and_write(distributed, client, sweep, st, lock, todo, skipped, t0, progress=progress,
                                     on_batch=on_batch, log=log)
        except _OutputStop as stop:
            lock.release()
            _discard_if_fresh(st, fresh)
            raise stop.error from None
        finally:
            lock.release()
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def _submit_and_write(distributed, client, sweep: Sweep, st: SweepStore, lock, todo: list[int], skipped: int,
                      t0: float, *, progress: bool, on_batch, log) -> SweepReport:
    """Submit the batches of ``todo`` to ``client`` and write each as it completes (the lock held)."""
    n_workers = len(client.scheduler_info().get("workers", {}))
    import importlib.util

    dashboard = client.dashboard_link if importlib.util.find_spec("bokeh") else None
    log(f"Dask scheduler {client.scheduler.address}, {n_workers} workers; dashboard "
        + (dashboard if dashboard else "unavailable (bokeh is not installed: pip install bokeh)"))
    batches = plan_batches(todo, sweep.effective_batch_size, max(1, n_workers))
    bar = _bar(sweep.n_cases, skipped, progress)
    failed, first_err, written, nb = 0, None, 0, 0
    futures: list = []
    lost: list[list[int]] = []
    lost_reason: str | None = None

    def submit(ids: list[int], attempt: int):
        fut = client.submit(_timed_batch, sweep, ids, key=f"sweep-{sweep.fingerprint()[:12]}-{ids[0]}-"
                            f"{uuid.uuid4().hex[:6]}", retries=sweep.retries, pure=False)
        meta[fut.key] = (ids, attempt)
        futures.append(fut)
        return fut

    meta: dict[str, tuple[list[int], int]] = {}
    try:
        # the sweep travels with each task (a few kB), so a restarted worker needs nothing scattered
        ac = distributed.as_completed([submit(ids, 0) for ids in batches])
        for fut in ac:
            ids, attempt = meta.pop(fut.key)
            try:
                table = fut.result()
            except Exception as exc:  # noqa: BLE001 - a batch whose workers kept dying (KilledWorker) or raising
                if attempt < sweep.retries:
                    log(f"batch from case {ids[0]} failed ({error_text(exc)}); resubmitting")
                    ac.add(submit(ids, attempt + 1))
                else:
                    lost.append(ids)
                    lost_reason = lost_reason or error_text(exc)
                continue
            lock.refresh()  # still this run's store (refused if another run took it over)
            st.write_batch(table)
            fut.release()
            nb += 1
            n, nbad, err = _batch_stats(table)
            stop = output_error(n, nbad, err) if nb == 1 else None
            if stop is not None:
                raise _OutputStop(stop)
            written += n
            failed += nbad
            first_err = first_err or err
            if bar is not None:
                bar.update(n)
            if on_batch is not None:
                on_batch(nb, written)
    finally:
        if bar is not None:
            bar.close()
        for f in futures:
            if not f.done():
                f.cancel()
    n_lost = sum(len(b) for b in lost)
    if n_lost:
        log(f"{n_lost} cases in {len(lost)} batches were not run ({lost_reason}); "
            "run again with --resume to retry them")
    return SweepReport(sweep.n_cases, skipped, written, failed, len(batches), time.perf_counter() - t0, st.path,
                       scheduler=client.scheduler.address, dashboard=dashboard, n_workers=n_workers,
                       first_error=first_err, n_lost=n_lost)
