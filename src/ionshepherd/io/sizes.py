"""The size budget: every input that sets an array size is estimated before anything is allocated.

A scenario reader (:mod:`ionshepherd.io.scenarios`) calls :func:`check` right after reading the keys
that set a size (altitude nodes, samples, pixels, segments, rings x sectors, cases, history rows,
force-table nodes) and before building anything; an estimate beyond :func:`memory_limit_bytes` is
refused with one line naming the file, the table and the key, the estimate and the fix::

    seed.toml: [orbit] altitude_step_km: 300,000,001 altitude nodes need ~425 GB (~2.5 h), limit 5.9 GB
    (expected: altitude_step_km >= 0.0705 km, or a larger limit: IONSHEPHERD_MEMORY_LIMIT=...)

The limit is a quarter of the machine's memory (``SC_PAGE_SIZE * SC_PHYS_PAGES / 4``; 4 GiB where the
system does not say), or the environment variable ``IONSHEPHERD_MEMORY_LIMIT`` in bytes, with an
optional suffix (``8G``, ``512M``, ``1.5GiB``, ``2e9``); ``docs/scenario.md`` documents it.

The per-item costs below were measured on the examples (CPython 3.11, numpy 2, on this project's
test machine) with :mod:`tracemalloc` (peak of the traced allocations, numpy's included) over two
sizes a factor 10 apart, so that the fixed part drops out; each constant is the measured slope rounded
up, so an estimate is an upper bound within a factor ~2 of the real peak for the measured paths.  The
seconds are the measured wall time per item on the same machine (2 shared cores), a rough guide only.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass

from ..errors import InputError

__all__ = ["ENV_VAR", "FALLBACK_LIMIT_BYTES", "memory_limit_bytes", "parse_size", "format_bytes", "format_seconds",
           "Estimate", "check", "budget_nodes", "budget_estimate", "simulation_samples", "simulation_estimate",
           "hold_segments_estimate", "pixels_estimate", "render_estimate", "segments_estimate", "faces_estimate",
           "sphere_faces", "grid_estimate", "sweep_estimate", "campaign_estimate", "resolved_samples_estimate",
           "force_table_nodes", "force_table_estimate", "BYTES_PER"]

#: The environment variable that sets the limit (bytes, or with a suffix: ``8G``, ``512M``).
ENV_VAR = "IONSHEPHERD_MEMORY_LIMIT"
#: The limit where the system does not report its memory.
FALLBACK_LIMIT_BYTES = 4 * 2**30

#: Measured bytes (and seconds) per item, see the module docstring; "x" notes how each was measured.
BYTES_PER = {
    # compute_budget, air_velocity = "exact", node-sum: 1370 B/node at 3e4 and 3e5 nodes (seed: 354 B)
    "budget_node": 1500.0,
    # simulate --json with the series: 1856 B/sample at 4e4 samples, 2301 at 4e3; the peak of the
    # whole command (result, JSON text) 4.7 kB/sample at 5e5 samples (2.35 GB)
    "simulation_sample": 5000.0,
    # zero-order hold: one bound (a float) and one held force (a tuple of 3) per segment, counted
    "hold_segment": 400.0,
    # render 1024^2 -> 2048^2 px: 68 B/px slope; 150 keeps the ray engine's per-ray buffers
    "render_pixel": 150.0,
    # the edge band's sub-pixel rays (1024^2 px, supersample 16): ~35 B/ray
    "render_subray": 60.0,
    # fixed part of a render (the ray engine, scipy): ~55 MB at 512^2 px
    "render_fixed": 60e6,
    # camera pipeline on a photo (grey, binary, labels, contour): counted, 8 + 1 + 8 + 8 B/px, x2
    "photo_pixel": 50.0,
    # force on a cylinder, contour and grid methods: 2128 B/segment (4 faces) at 2e4 and 2e5 segments
    "face": 550.0,
    # force method "surface": quadratic in the faces (pairwise shadowing): 27.5 MB at 2000 faces,
    # 425 MB at 8000 faces, i.e. ~6.6 B/face^2 (this constant multiplies faces^2)
    "surface_face2": 7.0,
    # grid method, rings x sectors elements: 182 B/element at 3.6e5 and 3.6e6 elements
    "grid_element": 250.0,
    # a sweep's case ids, batches and the resumed set: 163 B/case measured at 1e6 cases
    "sweep_case": 200.0,
    # a sweep store row: one 8-byte value per column (parquet may compress it), counted
    "store_value": 8.0,
    # a campaign history row: ~30 columns as Python floats in lists, then stacked: counted
    "history_row": 1200.0,
    # one resolved sample: ~30 state components in sol.y, t_eval and the interpolant's copy: counted
    "resolved_sample": 800.0,
    # a force-table node: the batch of poses projects every vertex: 152-155 B per node and vertex
    # (cylinders of 64 and 256 segments, step 5 deg)
    "table_node_vertex": 160.0,
}

SECONDS_PER = {
    "budget_node": 30e-6,
    "simulation_sample": 200e-6,
    "render_pixel": 1.2e-6,
    "render_subray": 1.0e-6,
    "face": 7e-6,
    "surface_face2": 8e-7,
    "sweep_case": None,
    "table_node_vertex": 1e-6,
}

_SUFFIX = {"": 1, "b": 1, "k": 10**3, "kb": 10**3, "kib": 2**10, "m": 10**6, "mb": 10**6, "mib": 2**20,
           "g": 10**9, "gb": 10**9, "gib": 2**30, "t": 10**12, "tb": 10**12, "tib": 2**40}


def parse_size(text: str) -> int:
    """``"8G"`` -> 8e9 bytes; ``"512MiB"``, ``"1.5GB"``, ``"2e9"`` and plain byte counts too.

    A single-letter suffix is decimal (``G`` = 10^9), ``GiB`` binary; case is ignored.
    """
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z]*)\s*", str(text))
    if not m or m.group(2).lower() not in _SUFFIX:
        raise ValueError(f"not a size: {text!r}")
    value = float(m.group(1)) * _SUFFIX[m.group(2).lower()]
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"not a positive size: {text!r}")
    return int(value)


def memory_limit_bytes() -> int:
    """The size budget in bytes: ``$IONSHEPHERD_MEMORY_LIMIT``, else a quarter of the machine's memory.

    Raises
    ------
    InputError
        If the environment variable is set to something that is not a size.
    """
    env = os.environ.get(ENV_VAR)
    if env is not None and env.strip():
        try:
            n = parse_size(env)
        except ValueError:
            raise InputError(ENV_VAR, f"got {env!r}",
                             "a size in bytes, or with a suffix such as 8G, 512M or 16GiB") from None
        if n < 10**6:  # below a megabyte nothing runs; "1e-3" is a slip, not a limit
            raise InputError(ENV_VAR, f"got {env!r} ({n} bytes)", "a size of a megabyte or more, such as 8G or 512M")
        return n
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return FALLBACK_LIMIT_BYTES
    return int(total // 4) if total > 0 else FALLBACK_LIMIT_BYTES


def format_bytes(n: float) -> str:
    """``1.49e10`` -> ``"14.9 GB"`` (decimal units, three significant digits)."""
    for unit, f in (("PB", 1e15), ("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= f:
            v = n / f
            return f"{v:.3g} {unit}" if v < 1e4 else f"{v:.3e} {unit}"
    return f"{n:.0f} B"


def format_seconds(s: float) -> str:
    """A rough duration: ``"~40 s"``, ``"~2.5 h"``, ``"~3 years"``."""
    for unit, f in (("years", 3.156e7), ("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if s >= f:
            return f"~{s / f:.2g} {unit}"
    return f"~{s:.2g} s"


@dataclass(frozen=True)
class Estimate:
    """What an input costs: ``count`` items (``what``), ``bytes`` at the peak, ``seconds`` (or None)."""

    count: float
    what: str
    bytes: float
    seconds: float | None = None

    def text(self) -> str:
        n = f"{self.count:,.0f}" if self.count < 1e15 else f"{self.count:.3g}"
        t = f" ({format_seconds(self.seconds)})" if self.seconds else ""
        return f"{n} {self.what} need ~{format_bytes(self.bytes)}{t}"


def check(section, key: str | None, estimate: Estimate, fix: str, limit_bytes: int | None = None) -> None:
    """Refuse ``estimate`` beyond the limit: a ScenarioError on ``[section] key`` naming the estimate.

    Parameters
    ----------
    section : ionshepherd.io.scenario.Section
        The table the key is in (gives the file and the table's name).
    key : str or None
        The key at fault.
    estimate : Estimate
    fix : str
        What to change, without the limit (the text adds "or a larger limit: IONSHEPHERD_MEMORY_LIMIT").
    limit_bytes : int, optional
        Default :func:`memory_limit_bytes`.
    """
    limit = memory_limit_bytes() if limit_bytes is None else limit_bytes
    if estimate.bytes > limit:
        raise section.error(key, f"{estimate.text()}, limit {format_bytes(limit)}",
                            f"{fix}, or a larger limit: {ENV_VAR}=<bytes, or e.g. 16G>")


def fits(estimate_bytes: float, limit_bytes: int | None = None) -> bool:
    """Whether ``estimate_bytes`` is within the limit."""
    return estimate_bytes <= (memory_limit_bytes() if limit_bytes is None else limit_bytes)


# --- budget --------------------------------------------------------------------------------------
def budget_nodes(start_m: float, end_m: float, step_m: float) -> float:
    """Altitude nodes of a budget (``BudgetCase.altitude_grid_m``): span / step + 2 (floats: no overflow)."""
    return max(start_m - end_m, 0.0) / step_m + 2.0


def budget_estimate(nodes: float) -> Estimate:
    """``compute_budget`` on ``nodes`` altitude nodes: 1.5 kB/node (measured 1370 B/node, exact air velocity)."""
    return Estimate(nodes, "altitude nodes", nodes * BYTES_PER["budget_node"], nodes * SECONDS_PER["budget_node"])


# --- simulate ------------------------------------------------------------------------------------
def simulation_samples(duration_periods: float, samples_per_period: float) -> float:
    """Samples of a simulation: duration x samples per period + 2."""
    return duration_periods * samples_per_period + 2.0


def simulation_estimate(samples: float) -> Estimate:
    """``simulate --json`` with the series: 2 kB/sample (measured 1.86-2.3 kB), ~0.2 ms/sample."""
    return Estimate(samples, "samples", samples * BYTES_PER["simulation_sample"],
                    samples * SECONDS_PER["simulation_sample"])


def hold_segments_estimate(segments: float) -> Estimate:
    """The zero-order hold's segments (duration / update_interval_s): one bound and one held force each."""
    return Estimate(segments, "hold segments", segments * BYTES_PER["hold_segment"], segments * 1e-3)


# --- camera --------------------------------------------------------------------------------------
def pixels_estimate(columns: float, rows: float) -> Estimate:
    """The photo pipeline on an N x M photo (grey, binary, labels): 50 B/px, counted."""
    n = float(columns) * float(rows)
    return Estimate(n, "pixels", n * BYTES_PER["photo_pixel"])


def render_estimate(columns: float, rows: float, supersample: int = 8) -> Estimate:
    """A synthetic photo: one ray per pixel, ``supersample^2`` per pixel of the edge band.

    The band is taken as ``min(N M, 10 (N + M))`` pixels (a 5-pixel band either side of a silhouette
    as long as the frame's perimeter); measured: 1024^2 px 189 MB (estimate 218 MB), 2048^2 px 403 MB
    (estimate 690 MB), 1024^2 px at supersample 16 367 MB (estimate 530 MB).
    """
    n = float(columns) * float(rows)
    edge = min(n, 10.0 * (float(columns) + float(rows)))
    sub = edge * float(supersample) ** 2 if supersample > 1 else 0.0
    b = BYTES_PER["render_fixed"] + n * BYTES_PER["render_pixel"] + sub * BYTES_PER["render_subray"]
    s = n * SECONDS_PER["render_pixel"] + sub * SECONDS_PER["render_subray"]
    return Estimate(n + sub, "rays", b, s)


# --- targets -------------------------------------------------------------------------------------
def faces_estimate(faces: float, method: str = "contour") -> Estimate:
    """The force on a target of ``faces`` triangles: 550 B/face (contour, grid; measured 2128 B per
    cylinder segment of 4 faces at 2e4 and 2e5 segments, ~25 us/segment); ``method = "surface"`` is
    quadratic (its shadowing pairs faces): 7 B/face^2 (measured 27.5 MB at 2000 faces, 425 MB at 8000),
    ~0.8 us/face^2."""
    f = float(faces)
    b = f * BYTES_PER["face"]
    s = f * SECONDS_PER["face"]
    if method == "surface":
        b += f * f * BYTES_PER["surface_face2"]
        s += f * f * SECONDS_PER["surface_face2"]
    return Estimate(f, "faces", b, s)


def segments_estimate(segments: float, method: str = "contour") -> Estimate:
    """A cylinder or frustum of ``segments`` sides: 4 faces per segment (:func:`faces_estimate`)."""
    e = faces_estimate(4.0 * float(segments), method)
    return Estimate(float(segments), "segments", e.bytes, e.seconds)


def sphere_faces(subdivisions: int) -> float:
    """Faces of an icosphere: 20 x 4^subdivisions."""
    return 20.0 * 4.0 ** float(subdivisions)


def grid_estimate(rings: float, sectors: float) -> Estimate:
    """The grid method's elements (rings x sectors): 250 B/element (measured 182), ~1 us/element."""
    n = float(rings) * float(sectors)
    return Estimate(n, "grid elements", n * BYTES_PER["grid_element"], n * 1e-6)


# --- sweep ---------------------------------------------------------------------------------------
def sweep_estimate(cases: float, columns: int) -> tuple[Estimate, float]:
    """A sweep's memory (case ids, batches, the set of done cases: 200 B/case, measured 163) and its
    store on disk (``columns`` 8-byte values a row), bytes."""
    return (Estimate(cases, "cases", cases * BYTES_PER["sweep_case"]),
            cases * columns * BYTES_PER["store_value"])


# --- campaign ------------------------------------------------------------------------------------
def campaign_estimate(max_duration_s: float, segment_s: float) -> Estimate:
    """History rows of a campaign (one per segment, max_duration / segment + 1), ~1.2 kB a row, counted."""
    rows = max_duration_s / segment_s + 1.0
    return Estimate(rows, "history rows (segments)", rows * BYTES_PER["history_row"])


def resolved_samples_estimate(segment_s: float, sample_s: float) -> Estimate:
    """Samples of one resolved segment (segment / sample_s), ~800 B each (the solution's copies), counted."""
    n = segment_s / sample_s + 2.0
    return Estimate(n, "samples per segment", n * BYTES_PER["resolved_sample"])


def force_table_nodes(distances: int, step_deg: float) -> float:
    """Nodes of a force table: distances x (180/step + 1) x (360/step)."""
    return float(distances) * (180.0 / step_deg + 1.0) * (360.0 / step_deg)


def force_table_estimate(distances: int, step_deg: float, vertices: int) -> Estimate:
    """Building a force table: every pose of one distance at once, each projecting every vertex.

    ``(180/step + 1) (360/step)`` poses x ``vertices`` x 160 B (one distance at a time; measured 152-155
    B on cylinders of 130 and 514 vertices at 5 deg, ~1 us per node and vertex) plus the table
    (3 floats per node); see the module docstring for the measurement.
    """
    per_plane = (180.0 / step_deg + 1.0) * (360.0 / step_deg)
    nodes = force_table_nodes(distances, step_deg)
    b = per_plane * max(vertices, 1) * BYTES_PER["table_node_vertex"] + nodes * 24.0
    s = nodes * max(vertices, 1) * SECONDS_PER["table_node_vertex"]
    return Estimate(nodes, "force-table nodes", b, s)
