"""The sweep file: :class:`Parameter`, :class:`Sweep` and their reader (``docs/scenario-sweep.md``).

A *sweep file* (TOML) names a base scenario, the command whose result is wanted (``force``,
``budget``, ``simulate``, ``camera``, ``campaign``), the scenario keys to vary by their dotted names
(``pose.krylov_deg[1]``, ``compensator.area_m2``...) and the outputs to keep (dotted paths into the
command's JSON result, ``force_N[2]``, ``impulse_Ns.saved``).  The tables and keys each command
reads, against which the sweep's keys are checked, come from :data:`ionshepherd.registry.COMMANDS`.

Grid parameters (``values``, ``linspace``, ``arange``) are combined as a Cartesian product (the
first parameter varies slowest) or zipped; every grid point is repeated ``samples`` times, each
replicate drawing the random parameters (``normal``, ``uniform``, ``lognormal``) afresh.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ScenarioError
from .keys import get_path, is_number, parse_key, to_python

__all__ = ["COMMANDS", "DISTRIBUTIONS", "MODES", "SWEEP_KEYS", "PARAMETER_KEYS", "DEFAULT_OUTPUTS", "DEFAULT_BATCH",
           "Parameter", "Sweep", "load_sweep", "sweep_from_dict", "known_keys"]

#: Commands a sweep can run.
COMMANDS = ("force", "budget", "simulate", "camera", "campaign")
#: Random distributions of a parameter.
DISTRIBUTIONS = ("normal", "uniform", "lognormal")
#: How a random draw is applied to the base value.
MODES = ("set", "add", "scale")
#: Keys of the [sweep] table.
SWEEP_KEYS = ("scenario", "command", "name", "combine", "samples", "seed", "outputs", "batch_size", "retries")
#: Keys of a [[parameter]] table.
PARAMETER_KEYS = ("key", "values", "labels", "linspace", "arange", "distribution", "mean", "std", "low", "high",
                  "median", "sigma", "mode")

#: Outputs kept when the sweep file gives none.
DEFAULT_OUTPUTS = {
    "force": ("force_N", "torque_Nm", "intercepted_fraction"),
    "budget": ("impulse_Ns.without_compensator", "impulse_Ns.with_compensator", "impulse_Ns.saved",
               "propellant_kg.saved", "thruster_off_altitude_km", "out_of_plane.impulse_Ns.extra"),
    "simulate": ("steady_amplitude_m", "impulse_per_orbit_Ns", "total_impulse_Ns"),
    "camera": ("force_N", "true_force_N", "force_error_N", "relative_error", "fz_relative_error", "z0_m"),
    "campaign": ("duration_days", "delta_v_m_s", "final_altitude_km", "impulse_Ns.main", "impulse_Ns.compensation",
                 "propellant_kg.compensation", "efficiency.mean"),
}

#: Default number of cases per task, by command (a force pose costs ~0.05 ms, a simulation seconds).
DEFAULT_BATCH = {"force": 4096, "budget": 16, "simulate": 1, "camera": 1, "campaign": 1}


def _err(where: str, problem: str, fix: str | None = None, source: str | None = None) -> ScenarioError:
    return ScenarioError(where, problem, fix, source)



# --------------------------------------------------------------------------------------------------
# The sweep file
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Parameter:
    """One varied scenario key.

    ``values`` is the grid (a tuple) for a grid parameter, ``None`` for a random one; a random
    parameter has ``distribution`` and its arguments in ``args`` (floats or lists of floats),
    ``mode`` says whether the draw replaces (``set``), is added to (``add``) or multiplies
    (``scale``) the base scenario's value.
    """

    key: str
    path: tuple
    values: tuple | None = None
    labels: tuple | None = None
    distribution: str | None = None
    args: dict = field(default_factory=dict)
    mode: str = "set"

    @property
    def is_random(self) -> bool:
        return self.distribution is not None

    def size(self) -> int:
        """Number of numbers one draw makes (1, or the length of a vector ``mean``/``std``...)."""
        n = 1
        for v in self.args.values():
            if isinstance(v, list):
                n = max(n, len(v))
        return n


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file (see :func:`load_sweep`)."""

    command: str
    base: dict
    base_source: str | None
    parameters: tuple[Parameter, ...]
    outputs: tuple[str, ...]
    combine: str = "product"
    samples: int = 1
    seed: int = 0
    batch_size: int = 0
    retries: int = 2
    name: str = "sweep"
    source: str | None = None

    # -- sizes -----------------------------------------------------------------------------------
    @property
    def grid(self) -> tuple[Parameter, ...]:
        return tuple(p for p in self.parameters if not p.is_random)

    @property
    def random(self) -> tuple[Parameter, ...]:
        return tuple(p for p in self.parameters if p.is_random)

    @property
    def grid_shape(self) -> tuple[int, ...]:
        if not self.grid:
            return ()
        if self.combine == "zip":
            return (len(self.grid[0].values),)
        return tuple(len(p.values) for p in self.grid)

    @property
    def n_grid(self) -> int:
        return int(np.prod(self.grid_shape, dtype=np.int64)) if self.grid else 1

    @property
    def n_cases(self) -> int:
        return self.n_grid * self.samples

    @property
    def effective_batch_size(self) -> int:
        return self.batch_size or DEFAULT_BATCH[self.command]

    def fingerprint(self) -> str:
        """SHA-256 of everything that decides the cases and their results (not batching or retries)."""
        spec = {
            "command": self.command, "base": self.base, "base_source": self.base_source and Path(self.base_source).name,
            "parameters": [[p.key, p.values, p.distribution, p.args, p.mode] for p in self.parameters],
            "outputs": list(self.outputs), "combine": self.combine, "samples": self.samples, "seed": self.seed,
        }
        text = json.dumps(spec, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    def as_dict(self) -> dict:
        return {
            "name": self.name, "command": self.command, "base_source": self.base_source, "source": self.source,
            "combine": self.combine, "samples": self.samples, "seed": self.seed, "n_cases": self.n_cases,
            "grid_shape": list(self.grid_shape), "outputs": list(self.outputs),
            "parameters": [{"key": p.key, "values": list(p.values) if p.values is not None else None,
                            "labels": list(p.labels) if p.labels else None, "distribution": p.distribution,
                            "args": p.args, "mode": p.mode} for p in self.parameters],
            "fingerprint": self.fingerprint(),
        }

    @property
    def column_names(self) -> list[str]:
        """Parameter columns in the store (a parameter's key, as written)."""
        return [p.key for p in self.parameters]


def load_sweep(path: str | os.PathLike) -> Sweep:
    """Read and validate a sweep file (``docs/scenario-sweep.md``).

    Raises
    ------
    ScenarioError
        Naming the table and key at fault, with the fix.
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise _err("file", f"{str(p)!r} not found", "the path of a sweep .toml file") from None
    except tomllib.TOMLDecodeError as exc:
        raise _err("file", f"{str(p)!r} is not valid TOML: {exc}") from None
    return sweep_from_dict(data, str(p))


def sweep_from_dict(data: dict, source: str | None = None, *, base: dict | None = None) -> Sweep:
    """Validate a parsed sweep file.  ``base`` (a parsed scenario) replaces ``[sweep] scenario`` if given."""
    from ..io.scenario import Section, load_scenario

    for k in data:
        if k not in ("sweep", "parameter", "scenario"):
            close = difflib.get_close_matches(k, ["sweep", "parameter", "scenario"], n=1)
            raise _err(f"[{k}]", "unknown table", f"did you mean [{close[0]}]?" if close else
                       "[sweep], [[parameter]] and optionally [scenario] (overrides of the base)", source)
    t = Section(data.get("sweep"), "sweep", source)
    if "sweep" not in data:
        raise _err("[sweep]", "missing table", "a [sweep] table with scenario, command and outputs", source)
    t.check_unknown(SWEEP_KEYS)
    command = t.str("command", choices=COMMANDS)
    base_source = None
    if base is None:
        scen_path = t.path("scenario")
        base = load_scenario(scen_path).data
        base_source = str(scen_path)
    base = copy.deepcopy(base)
    if "scenario" in data:  # inline overrides of the base scenario: [scenario.pose] ...
        over = data["scenario"]
        if not isinstance(over, dict):
            raise _err("[scenario]", "is not a table", "tables that override the base scenario's", source)
        known = known_keys(command)
        for tname, sub in over.items():
            if known is None:
                break
            if tname not in known:
                close = difflib.get_close_matches(tname, list(known), n=1)
                raise _err(f"[scenario.{tname}]", f"the {command!r} command reads no table [{tname}]",
                           f"did you mean [scenario.{close[0]}]?" if close else
                           "one of " + ", ".join(f"[scenario.{k}]" for k in known), source)
            if not isinstance(sub, dict):
                raise _err(f"[scenario] {tname}", "is not a table", f"a [scenario.{tname}] table", source)
            for k in sub:
                if k not in known[tname]:
                    close = difflib.get_close_matches(k, list(known[tname]), n=1)
                    raise _err(f"[scenario.{tname}] {k}", "unknown key",
                               f"did you mean {close[0]!r}?" if close else "one of " + ", ".join(known[tname]), source)
        _deep_update(base, over)
    _require_command(t, command)
    combine = t.str("combine", "product", choices=("product", "zip"))
    samples = t.int("samples", 1, min=1)
    seed = t.int("seed", 0, min=0)
    batch = t.int("batch_size", 0, min=0)
    retries = t.int("retries", 2, min=0, max=100)
    name = t.str("name", Path(source).stem if source else "sweep")
    outs_raw = t.raw("outputs", list(DEFAULT_OUTPUTS[command]))
    if not isinstance(outs_raw, list) or not outs_raw or not all(isinstance(o, str) for o in outs_raw):
        raise t.error("outputs", f"got {outs_raw!r}", "a list of dotted paths into the command's JSON result, "
                      "such as [\"force_N[2]\", \"intercepted_fraction\"]")
    for o in outs_raw:
        try:
            parse_key(o)
        except ValueError as exc:
            raise t.error("outputs", str(exc), "dotted names with [index], such as 'impulse_Ns.saved'") from None
    if len(set(outs_raw)) != len(outs_raw):
        raise t.error("outputs", "lists a path twice", "each output once")

    raw_params = data.get("parameter", [])
    if not isinstance(raw_params, list) or not all(isinstance(x, dict) for x in raw_params):
        raise _err("[[parameter]]", "is not an array of tables", "one [[parameter]] table per varied key", source)
    params = tuple(_parameter(Section(x, f"parameter[{i}]", source), command, base)
                   for i, x in enumerate(raw_params))
    keys = [p.key for p in params]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:
        raise _err("[[parameter]] key", f"{sorted(dup)[0]!r} is varied twice", "one [[parameter]] per key", source)
    names = set(keys)
    clash = [o for o in outs_raw if o in names or o in ("case_id", "status", "error", "grid_index", "replicate")]
    if clash:
        raise t.error("outputs", f"{clash[0]!r} is also a parameter or a reserved column", "rename or remove it")
    grid = [p for p in params if not p.is_random]
    rnd = [p for p in params if p.is_random]
    if combine == "zip" and grid and len({len(p.values) for p in grid}) > 1:
        lens = ", ".join(f"{p.key}: {len(p.values)}" for p in grid)
        raise t.error("combine", f"'zip' needs grids of one length (got {lens})",
                      "equal-length grids, or combine = 'product'")
    if rnd and "samples" not in t:
        raise t.error("samples", "missing: the sweep has random parameters", "the number of Monte Carlo samples per grid point")
    if rnd and "seed" not in t:
        raise t.error("seed", "missing: the sweep has random parameters", "an integer seed, so that the draws can be repeated")
    sw = Sweep(command=command, base=base, base_source=base_source, parameters=params, outputs=tuple(outs_raw),
               combine=combine, samples=samples, seed=seed, batch_size=batch, retries=retries, name=name,
               source=source)
    _check_cases(t, sw, source)
    return sw


def _check_cases(t, sw: "Sweep", source: str | None) -> None:
    """The size budget of a sweep (:mod:`ionshepherd.io.sizes`): its case ids, batches and resumed set in
    memory, its store on disk (reported); the largest factor of the case count is named."""
    from ..io import sizes

    columns = len(sw.parameters) + len(sw.outputs) + 5  # case_id, status, error, grid_index, replicate
    est, store_bytes = sizes.sweep_estimate(float(sw.n_cases), columns)
    if sizes.fits(est.bytes):
        return
    allowed = int(sizes.memory_limit_bytes() / sizes.BYTES_PER["sweep_case"])
    store = f" (and a store of ~{sizes.format_bytes(store_bytes)})"
    grid = [(len(p.values), i, p) for i, p in enumerate(sw.parameters) if not p.is_random]
    est = sizes.Estimate(est.count, "cases" + store, est.bytes, est.seconds)
    if sw.samples > 1 and (not grid or sw.samples >= max(g[0] for g in grid)):
        sizes.check(t, "samples", est, f"at most {allowed:,} cases (samples x grid points)")
    n, i, p = max(grid, key=lambda g: g[0])
    pt = _section(sw.source, i)
    kind = next((k for k in ("values", "linspace", "arange") if k in (pt.data if pt else {})), None)
    sizes.check(pt if pt is not None else t, kind, est,
                f"a coarser grid for {p.key!r} (at most {allowed:,} cases in all)")


def _check_values(t, key: str, n: float) -> None:
    """A grid of ``n`` values is at least ``n`` cases: refuse it before the values exist."""
    from ..io import sizes

    est, _ = sizes.sweep_estimate(n, 1)
    allowed = int(sizes.memory_limit_bytes() / sizes.BYTES_PER["sweep_case"])
    sizes.check(t, key, sizes.Estimate(n, "values (cases)", est.bytes), f"at most {allowed:,} values")


def _section(source: str | None, i: int):
    """The ``[[parameter]]`` table ``i`` of the sweep file (for the error's table name), or None."""
    from ..io.scenario import Section

    try:
        data = tomllib.loads(Path(source).read_text(encoding="utf-8")) if source else None
        return Section(data["parameter"][i], f"parameter[{i}]", source) if data else None
    except (OSError, KeyError, IndexError, tomllib.TOMLDecodeError):
        return None


def _deep_update(dst: dict, src: dict) -> None:
    for k, v in src.items():
        if isinstance(v, dict) and isinstance(dst.get(k), dict):
            _deep_update(dst[k], v)
        else:
            dst[k] = copy.deepcopy(v)


def _require_command(t, command: str) -> None:
    """The registry must hold the command (an install without the campaign has no ``campaign``)."""
    from ..registry import COMMANDS as REGISTRY

    if command not in REGISTRY:
        have = [c for c in COMMANDS if c in REGISTRY]
        raise t.error("command", f"{command!r} is not a command of this install",
                      "one of " + ", ".join(repr(c) for c in have))


def known_keys(command: str) -> dict[str, tuple[str, ...]] | None:
    """Table -> keys the command reads (``COMMANDS[command].tables`` of :mod:`ionshepherd.registry`).

    None when the registry gives no tables: the keys are then checked against the base scenario only.
    """
    from ..registry import COMMANDS as REGISTRY

    cmd = REGISTRY.get(command)
    tables = getattr(cmd, "tables", None) if cmd is not None else None
    return {k: tuple(v) for k, v in tables.items()} if tables else None



def _parameter(t, command: str, base: dict) -> Parameter:
    t.check_unknown(PARAMETER_KEYS)
    key = t.str("key")
    try:
        path = parse_key(key)
    except ValueError as exc:
        raise t.error("key", str(exc), "a dotted scenario key such as 'pose.krylov_deg[1]' or 'compensator.area_m2'") from None
    known = known_keys(command)
    table = path[0]
    if isinstance(table, int):
        raise t.error("key", f"{key!r} starts with an index", "a table name first")
    if known is not None:
        if table not in known:
            close = difflib.get_close_matches(table, list(known), n=1)
            raise t.error("key", f"{key!r}: the {command!r} command reads no table [{table}]",
                          f"did you mean {close[0]!r}?" if close else "one of " + ", ".join(f"[{k}]" for k in known))
        if len(path) > 1 and isinstance(path[1], str) and path[1] not in known[table]:
            close = difflib.get_close_matches(path[1], list(known[table]), n=1)
            raise t.error("key", f"{key!r}: [{table}] has no key {path[1]!r}",
                          f"did you mean '{table}.{close[0]}'?" if close else "one of " + ", ".join(known[table]))
    else:
        try:
            get_path(base, path[:-1]) if len(path) > 1 else None
        except KeyError as exc:
            raise t.error("key", f"{key!r} is not in the base scenario ({exc.args[0]})", "a key of the base scenario") from None
    if any(isinstance(p, int) for p in path):
        try:
            get_path(base, path)
        except KeyError as exc:
            raise t.error("key", f"{key!r}: the base scenario has no such element ({exc.args[0]})",
                          "index an array that the base scenario gives in full") from None

    grid_keys = [k for k in ("values", "linspace", "arange") if k in t]
    has_dist = "distribution" in t
    if len(grid_keys) + has_dist != 1:
        got = ", ".join(grid_keys + (["distribution"] if has_dist else [])) or "none"
        raise t.error(None, f"give exactly one of values, linspace, arange, distribution (got {got})",
                      "values = [...], linspace = [start, stop, num], arange = [start, stop, step] or "
                      "distribution = 'normal' | 'uniform' | 'lognormal'")
    mode = t.str("mode", "set", choices=MODES)
    if not has_dist:
        for k in ("mean", "std", "low", "high", "median", "sigma"):
            if k in t:
                raise t.error(k, "is for a random parameter", "remove it, or give distribution = ...")
        if mode != "set":
            raise t.error("mode", "applies to random parameters", "remove it (a grid value replaces the base value)")
        kind = grid_keys[0]
        if kind == "values":
            vals = t.raw("values")
            if not isinstance(vals, list) or not vals:
                raise t.error("values", f"got {vals!r}", "a non-empty list of values for the key")
            values = tuple(to_python(v) for v in vals)
        elif kind == "linspace":
            a = t.raw("linspace")
            if (not isinstance(a, list) or len(a) != 3 or not all(is_number(x) for x in a)
                    or not float(a[2]).is_integer() or a[2] < 1):
                raise t.error("linspace", f"got {a!r}", "[start, stop, num] with num an integer >= 1")
            _check_values(t, "linspace", float(a[2]))
            values = tuple(float(v) for v in np.linspace(float(a[0]), float(a[1]), int(a[2])))
        else:
            a = t.raw("arange")
            if not isinstance(a, list) or len(a) != 3 or not all(is_number(x) for x in a) or a[2] == 0:
                raise t.error("arange", f"got {a!r}", "[start, stop, step] with step != 0 (stop excluded)")
            span = (a[1] - a[0]) / a[2]
            if not math.isfinite(span):
                raise t.error("arange", f"got {a!r}", "finite start, stop and step")
            if span >= 1:
                _check_values(t, "arange", span)
            n = int(math.ceil(span - 1e-12))
            if n < 1:
                raise t.error("arange", f"{a!r} is empty", "start, stop and a step that goes from start towards stop")
            if all(isinstance(x, int) for x in a):
                values = tuple(int(a[0] + i * a[2]) for i in range(n))
            else:
                values = tuple(float(a[0]) + i * float(a[2]) for i in range(n))
        labels = None
        if "labels" in t:
            lab = t.raw("labels")
            if not isinstance(lab, list) or len(lab) != len(values) or not all(isinstance(x, str) for x in lab):
                raise t.error("labels", f"got {lab!r}", f"a list of {len(values)} strings, one per value")
            labels = tuple(lab)
        return Parameter(key, path, values=values, labels=labels)
    if "labels" in t:
        raise t.error("labels", "is for a grid of values", "remove it")
    dist = t.str("distribution", choices=DISTRIBUTIONS)
    need = {"normal": ("mean", "std"), "uniform": ("low", "high"), "lognormal": ("median", "sigma")}[dist]
    for k in ("mean", "std", "low", "high", "median", "sigma"):
        if k in t and k not in need:
            raise t.error(k, f"is not an argument of distribution = {dist!r}", "only " + " and ".join(need))
    args: dict[str, Any] = {}
    for k in need:
        if k == "mean" and k not in t and mode == "add":
            args[k] = 0.0
            continue
        if k == "median" and k not in t and mode == "scale":
            args[k] = 1.0
            continue
        v = t.raw(k)
        ok = is_number(v) or (isinstance(v, list) and v and all(is_number(x) for x in v))
        if not ok:
            raise t.error(k, f"got {v!r}", "a number, or a list of numbers (one per component)")
        args[k] = [float(x) for x in v] if isinstance(v, list) else float(v)
    lens = {len(v) for v in args.values() if isinstance(v, list)}
    if len(lens) > 1:
        raise t.error(need[1], "the vector arguments have different lengths", "lists of one length")
    for k in ("std", "sigma"):
        if k in args and np.any(np.asarray(args[k]) < 0):
            raise t.error(k, f"got {args[k]!r}", "a spread >= 0")
    if dist == "uniform" and np.any(np.asarray(args["high"]) < np.asarray(args["low"])):
        raise t.error("high", "is below low", "low <= high")
    if dist == "lognormal" and np.any(np.asarray(args["median"]) <= 0):
        raise t.error("median", f"got {args['median']!r}", "a positive median")
    p = Parameter(key, path, distribution=dist, args=args, mode=mode)
    if mode != "set" or p.size() > 1:
        try:
            old = get_path(base, path)
        except KeyError:
            if mode != "set":
                raise t.error("mode", f"{mode!r} needs a base value of {key!r}, and the base scenario has none",
                              "give the key in the base scenario, or mode = 'set'") from None
            old = None
        if old is not None and p.size() > 1 and np.shape(old) != (p.size(),):
            raise t.error("key", f"vector draws of {p.size()} components for a base value of shape {np.shape(old)}",
                          "arguments with one component per element of the base value, or scalars")
    return p
