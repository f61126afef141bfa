"""Parametric sweeps and Monte Carlo campaigns over any scenario, serially or on a Dask cluster.

A *sweep file* (TOML, ``docs/scenario-sweep.md``, user guide ``docs/sweeps.md``) names a base
scenario, the command whose result is wanted (``force``, ``budget``, ``simulate``, ``camera``,
``campaign``), the scenario keys to vary and the outputs to keep.  The package, split along its seams:

* :mod:`~ionshepherd.sweep.keys` -- dotted keys (``pose.krylov_deg[1]``): parse, read, write;
* :mod:`~ionshepherd.sweep.spec` -- :class:`Parameter`, :class:`Sweep` and the sweep-file reader;
* :mod:`~ionshepherd.sweep.cases` -- each case's parameter values (its own random stream
  ``default_rng([seed, case_id])``), scenario and the batches;
* :mod:`~ionshepherd.sweep.evaluate` -- a batch of cases through :func:`ionshepherd.registry.run_scenario`
  (the pose-only force sweep vectorised through ``beam_force_batch``), one row per case;
* :mod:`~ionshepherd.sweep.store` -- :class:`SweepStore`, Parquet part files written atomically;
* :mod:`~ionshepherd.sweep.lock` -- :class:`StoreLock`, one run at a time writes a store;
* :mod:`~ionshepherd.sweep.run` -- :func:`run_sweep`, serially or as Dask tasks, with resume, holding the
  store's lock.

The sweep sits above :mod:`ionshepherd.registry` and :mod:`ionshepherd.io`, below the commands; it
never names a command module.  Dask is imported only by :func:`run_sweep_dask`; the rest needs
numpy, and the store pyarrow and pandas (the ``sweep`` extra).
"""

from __future__ import annotations

from .cases import camera_noise_seed, case_parameters, case_rng, case_scenario, plan_batches
from .evaluate import evaluate_batch, evaluate_batch_table, evaluate_scenario, rows_to_table
from .keys import get_path, parse_key
from .run import SweepReport, run_sweep, run_sweep_dask, run_sweep_serial
from .spec import (
    COMMANDS,
    DEFAULT_OUTPUTS,
    DISTRIBUTIONS,
    PARAMETER_KEYS,
    SWEEP_KEYS,
    Parameter,
    Sweep,
    load_sweep,
    sweep_from_dict,
)
from .lock import StoreLock
from .store import SweepStore, output_kind, read_store

__all__ = [
    "COMMANDS", "DISTRIBUTIONS", "Parameter", "Sweep", "SweepStore", "SweepReport", "load_sweep", "sweep_from_dict",
    "case_parameters", "case_scenario", "evaluate_batch", "evaluate_batch_table", "evaluate_scenario", "run_sweep",
    "run_sweep_serial", "run_sweep_dask", "plan_batches", "parse_key", "get_path", "DEFAULT_OUTPUTS", "SWEEP_KEYS",
    "PARAMETER_KEYS", "case_rng", "camera_noise_seed", "rows_to_table", "output_kind", "read_store",
    "StoreLock",
]
