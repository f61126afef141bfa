"""Figures of a sweep store: a quantity against its parameters, or its distribution.

* a quantity against one grid parameter (a line; the mean and the spread over the other
  parameters and the Monte Carlo samples), or two (a map of the mean over the rest);
* the distribution of a quantity over the Monte Carlo samples (histogram, with mean, std and the
  2.5/97.5 % quantiles);
* the momentum-transfer efficiency map, F_z over the beam thrust (``momentum_transfer_efficiency``
  or ``intercepted_fraction``) against the target's distance and the beam's divergence, one panel
  per target (``by``).

The functions take the store's rows as a pandas DataFrame (``ionshepherd.sweep.SweepStore.read``)
and write PNG files; matplotlib is imported only when plotting.  Axes are named from
:mod:`ionshepherd.io.plots.labels` ("position z (m)", not ``pose.position_m[2]``); values that are
round-off of their quantity's scale (:func:`quantity_scale`, :mod:`ionshepherd.io.format`) are drawn
as 0, and a quantity that is zero to round-off everywhere is not mapped as a colour map: its panel
says so instead.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ...errors import IonShepherdError
from ..format import ROUNDOFF_RELATIVE, is_zero_to_roundoff, zero_roundoff
from .labels import axis_label, short_label

__all__ = ["summary_plots", "plot_line", "plot_map", "plot_hist", "quantity_values", "quantity_scale"]

#: Dimensionless shares whose natural scale is 1 (a share of 1e-20 is round-off of nothing at all).
UNIT_SCALE = ("intercepted_fraction", "momentum_transfer_efficiency", "covered_fraction")

#: ``[i][j]`` at the end of a quantity's name (one component of a list column).
_TRAILING_INDICES = re.compile(r"(?:\[\d+\])+$")


def quantity_values(df, name: str) -> np.ndarray:
    """A column of the store as floats: a scalar output, or one component of a list output (``force_N[2]``)."""
    if name in df.columns:
        col = df[name]
        if len(col) and isinstance(col.iloc[0], (list, np.ndarray)):
            raise IonShepherdError(f"--quantity {name}: is a list; name one component, e.g. {name}[0]")
        return np.asarray(col, dtype=float)
    m = _TRAILING_INDICES.search(name)
    idx = tuple(int(k) for k in re.findall(r"\[(\d+)\]", m.group(0))) if m else ()
    base = name[: name.index("[")] if "[" in name else name
    if base not in df.columns or not idx:
        cols = [c for c in df.columns if c not in ("case_id", "status", "error", "batch_wall_s", "worker")]
        raise IonShepherdError(f"--quantity {name}: no such column; columns: " + ", ".join(cols))

    def pick(v):
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return math.nan
        for depth, k in enumerate(idx):
            try:
                v = v[k]
            except (IndexError, TypeError, KeyError):
                size = len(v) if hasattr(v, "__len__") else 0
                where = base + "".join(f"[{j}]" for j in idx[:depth])
                fix = f"an index from 0 to {size - 1}" if size else "fewer indices"
                raise IonShepherdError(f"--quantity {name}: {where} has {size} component(s) (fix: {fix})") from None
        return math.nan if v is None else float(v)

    return np.array([pick(v) for v in df[base]], dtype=float)


def quantity_scale(df, name: str) -> float:
    """The scale of a quantity in the store, against which its round-off is judged.

    A component of a list output (``force_N[0]``) is judged against the largest norm of its vector
    over the cases (a lateral force of 1e-21 N beside F_z = 0.07 N is round-off); a share
    (:data:`UNIT_SCALE`) against 1; any other scalar against its own largest magnitude.
    """
    base = name[: name.index("[")] if "[" in name else name
    if base in UNIT_SCALE:
        return 1.0
    if base != name and base in df.columns:
        norms = []
        for v in df[base]:
            try:
                a = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                continue
            if a.size and np.all(np.isfinite(a)):
                norms.append(float(np.linalg.norm(a)))
        if norms:
            return max(norms)
    v = quantity_values(df, name)
    v = v[np.isfinite(v)]
    return float(np.max(np.abs(v))) if v.size else 0.0


def _clean(df, q: str) -> np.ndarray:
    """The quantity's values with round-off of its scale set to 0."""
    return zero_roundoff(quantity_values(df, q), quantity_scale(df, q))


def _scalar_outputs(man: dict, df) -> list[str]:
    out = []
    ok = df[df["status"] == "ok"] if "status" in df else df
    for o in man["outputs"]:
        if o not in df.columns:
            continue
        first = next((v for v in ok[o] if v is not None), None)
        if isinstance(first, (list, np.ndarray)):
            out.extend(f"{o}[{i}]" for i in range(len(first)))
        elif first is None or isinstance(first, (int, float, np.floating)):
            out.append(o)
    return list(dict.fromkeys(out))


def _apply_where(df, where: Sequence[str]):
    for w in where:
        if "=" not in w:
            raise IonShepherdError(f"--where {w!r}: expected KEY=VALUE")
        k, v = w.split("=", 1)
        if k not in df.columns:
            raise IonShepherdError(f"--where {k}: no such parameter column")
        col = df[k]
        if col.dtype.kind in "fi":
            df = df[np.isclose(col.astype(float), float(v))]
        else:
            lab = df[k + ":label"] if k + ":label" in df else col
            df = df[(col == v) | (lab == v)]
        if df.empty:
            raise IonShepherdError(f"--where {w}: no case has this value")
    return df


def _values_label(df, key: str) -> np.ndarray:
    if key + ":label" in df.columns:
        return np.asarray(df[key + ":label"])
    return np.asarray(df[key])


# --- plots ------------------------------------------------------------------------------------------------


def plot_line(df, x: str, q: str, path: Path, *, title: str = "") -> Path:
    """Mean of ``q`` against the parameter ``x`` over every other parameter and sample, with min-max and +-1 std."""
    from . import pyplot, save_figure

    plt = pyplot()
    xv = np.asarray(df[x], dtype=float)
    yv = _clean(df, q)
    ux = np.unique(xv[np.isfinite(xv)])
    mean = np.array([np.nanmean(yv[xv == u]) if np.any(np.isfinite(yv[xv == u])) else np.nan for u in ux])
    std = np.array([np.nanstd(yv[xv == u]) if np.any(np.isfinite(yv[xv == u])) else np.nan for u in ux])
    lo = np.array([np.nanmin(yv[xv == u]) if np.any(np.isfinite(yv[xv == u])) else np.nan for u in ux])
    hi = np.array([np.nanmax(yv[xv == u]) if np.any(np.isfinite(yv[xv == u])) else np.nan for u in ux])
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(ux, mean, "-o", ms=3, label="mean")
    if np.any(hi > lo):
        ax.fill_between(ux, mean - std, mean + std, alpha=0.3, label="+-1 std")
        ax.fill_between(ux, lo, hi, alpha=0.12, label="min-max")
        ax.legend(fontsize=8)
    from . import roundoff_ylim

    roundoff_ylim(ax, yv)  # a constant efficiency is drawn flat, not as its last-bit steps
    ax.set_xlabel(axis_label(x))
    ax.set_ylabel(axis_label(q))
    ax.grid(alpha=0.3)
    ax.set_title(title or f"{short_label(q)} against {short_label(x)}", fontsize=9)
    return save_figure(fig, path)


def _grid_mean(df, x: str, y: str, q: str, scale: float):
    xv, yv = np.asarray(df[x], dtype=float), np.asarray(df[y], dtype=float)
    zv = zero_roundoff(quantity_values(df, q), scale)
    ux, uy = np.unique(xv), np.unique(yv)
    ix, iy = np.searchsorted(ux, xv), np.searchsorted(uy, yv)
    s = np.zeros((len(uy), len(ux)))
    n = np.zeros((len(uy), len(ux)))
    ok = np.isfinite(zv)
    np.add.at(s, (iy[ok], ix[ok]), zv[ok])
    np.add.at(n, (iy[ok], ix[ok]), 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        m = np.where(n > 0, s / np.maximum(n, 1), np.nan)
    return ux, uy, zero_roundoff(m, scale)


def plot_map(df, x: str, y: str, q: str, path: Path, *, by: str | None = None, title: str = "",
             contour_levels: Sequence[float] | None = None, cmap: str = "viridis") -> Path:
    """A map of the mean of ``q`` over (``x``, ``y``), one panel per value of ``by``; NaN (failed) cells blank."""
    from . import pyplot, save_figure

    plt = pyplot()
    groups: list[tuple[str, Any]] = [("", df)]
    if by:
        labels = _values_label(df, by)
        groups = [(str(v), df[labels == v]) for v in dict.fromkeys(labels)]
    scale = quantity_scale(df, q)
    grids = [(name, *_grid_mean(g, x, y, q, scale)) for name, g in groups]
    allz = np.concatenate([m[np.isfinite(m)].ravel() for *_, m in grids]) if grids else np.array([])
    vmin, vmax = (float(allz.min()), float(allz.max())) if allz.size else (0.0, 1.0)
    zero = is_zero_to_roundoff(allz, scale) or (allz.size and scale == 0.0)
    n = len(grids)
    fig, axes = plt.subplots(1, n, figsize=(4.8 * n + 1.2, 4.2), squeeze=False)
    im = None
    for ax, (name, ux, uy, m) in zip(axes[0], grids):
        if zero:  # no colour map of round-off: a uniform panel that says so
            ax.set_xlim(float(np.min(ux)), float(np.max(ux)) if len(ux) > 1 else float(np.min(ux)) + 1)
            ax.set_ylim(float(np.min(uy)), float(np.max(uy)) if len(uy) > 1 else float(np.min(uy)) + 1)
            ax.text(0.5, 0.5, f"{short_label(q)} is 0 in every case\n(zero to round-off: below "
                    f"{ROUNDOFF_RELATIVE:g} of its scale, {scale:.3g})", ha="center", va="center",
                    transform=ax.transAxes, fontsize=9)
        else:
            im = ax.pcolormesh(ux, uy, m, shading="nearest", cmap=cmap, vmin=vmin, vmax=vmax)
            if contour_levels and len(ux) > 1 and len(uy) > 1 and np.isfinite(m).sum() > 3:
                cs = ax.contour(ux, uy, m, levels=list(contour_levels), colors="w", linewidths=0.7)
                ax.clabel(cs, fontsize=7, fmt="%g")
        ax.set_xlabel(axis_label(x))
        ax.set_ylabel(axis_label(y))
        ax.set_title(f"{short_label(by)} = {name}" if by else "", fontsize=9)
    if im is not None:
        fig.colorbar(im, ax=list(axes[0]), label=axis_label(q))
    others = [short_label(c) for c in df.columns if c not in (x, y, by) and c in _params(df)]
    fig.suptitle(title or (f"{short_label(q)}" + (f" (mean over {', '.join(others)})" if others else "")), fontsize=9)
    return save_figure(fig, path)


def _params(df) -> list[str]:
    return list(df.attrs.get("parameters", []))


def plot_hist(df, q: str, path: Path, *, title: str = "", bins: int = 40, by: str | None = None) -> Path:
    """Distribution of ``q`` over the cases, with its mean, std and 2.5 / 97.5 % quantiles; one
    histogram per value of ``by`` (overlaid) if given."""
    from . import pyplot, save_figure

    plt = pyplot()
    groups = [("", df)]
    if by:
        labels = _values_label(df, by)
        groups = [(f"{short_label(by)} = {v}", df[labels == v]) for v in dict.fromkeys(labels)]
    fig, ax = plt.subplots(figsize=(6.4, 4.2 + 0.25 * len(groups)))
    lines = []
    scale = quantity_scale(df, q)
    allv = zero_roundoff(quantity_values(df, q), scale)
    allv = allv[np.isfinite(allv)]
    edges = np.histogram_bin_edges(allv, bins=min(bins, max(5, allv.size // 5))) if allv.size else 10
    for k, (name, g) in enumerate(groups):
        v = zero_roundoff(quantity_values(g, q), scale)
        v = v[np.isfinite(v)]
        if v.size == 0:
            continue
        ax.hist(v, bins=edges, color=f"C{k}", alpha=0.8 if len(groups) == 1 else 0.5, label=name or None)
        mu, sd = float(np.mean(v)), float(np.std(v, ddof=1)) if v.size > 1 else 0.0
        q1, q2 = np.quantile(v, [0.025, 0.975])
        for xv, ls in ((mu, "-"), (q1, ":"), (q2, ":")):
            ax.axvline(xv, color=f"C{k}" if len(groups) > 1 else "k", ls=ls, lw=0.9)
        lines.append(f"{name + ': ' if name else ''}N = {v.size}, mean {mu:.4g}, std {sd:.3g}, "
                     f"95 % in [{q1:.4g}, {q2:.4g}]")
    if not lines:
        ax.text(0.5, 0.5, "no successful case", ha="center", transform=ax.transAxes)
    if len(groups) > 1:
        ax.legend(fontsize=8)
    if allv.size and not np.any(allv):
        lines.append(f"zero to round-off in every case (below {ROUNDOFF_RELATIVE:g} of its scale, {scale:.3g})")
    ax.set_title("\n".join([title or short_label(q)] + lines), fontsize=8)
    ax.set_xlabel(axis_label(q))
    ax.set_ylabel("cases")
    return save_figure(fig, path)


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name).strip("_")


def summary_plots(manifest: dict, df, out_dir: str | Path, *, quantities: Sequence[str] | None = None,
                  x: str | None = None, y: str | None = None, by: str | None = None, kind: str = "auto",
                  where: Sequence[str] = (), source: str | Path | None = None) -> list[Path]:
    """The summary plots of a sweep store's rows (see the module docstring); returns the files written.

    Parameters
    ----------
    manifest : dict
        The store's ``_sweep.json`` (its ``parameters`` and ``outputs``).
    df : pandas.DataFrame
        The store's rows (``SweepStore.read()``).
    out_dir : path
        Folder for the PNG files (made if needed).
    source : path, optional
        The store, for error messages.
    """
    from ..atomic import prepare_output_dir

    man, store = manifest, source if source is not None else "the sweep store"
    out = prepare_output_dir(out_dir)
    params = [p["key"] for p in man["parameters"]]
    grid = [p["key"] for p in man["parameters"] if p["distribution"] is None]
    rnd = [p["key"] for p in man["parameters"] if p["distribution"] is not None]
    df = df[df["status"] == "ok"] if "status" in df else df
    if df.empty:
        raise IonShepherdError(f"{store}: no successful case to plot")
    df = _apply_where(df, where)
    df.attrs["parameters"] = params
    for k in (x, y, by):
        if k and k not in df.columns:
            raise IonShepherdError(f"{k}: not a parameter of this sweep; parameters: {', '.join(params)}")
    numeric = [k for k in grid if df[k].dtype.kind in "fiu"]
    categorical = [k for k in grid if k not in numeric]
    qs = list(quantities) if quantities else _scalar_outputs(man, df)
    written: list[Path] = []
    if kind == "efficiency":
        qname = next((q for q in ("momentum_transfer_efficiency", "intercepted_fraction") if q in df.columns), None)
        if quantities:
            qname = quantities[0]
        if qname is None:
            raise IonShepherdError("--kind efficiency: the sweep keeps neither momentum_transfer_efficiency nor "
                                   "intercepted_fraction; add one to [sweep] outputs")
        xk = x or next((k for k in grid if k.startswith("pose.position_m")), None)
        yk = y or next((k for k in grid if k.startswith("beam.divergence_deg")), None)
        if not (xk and yk):
            raise IonShepherdError("--kind efficiency: needs a distance (pose.position_m[2]) and a divergence "
                                   "(beam.divergence_deg) grid, or --x and --y")
        byk = by or next((k for k in categorical + numeric if k not in (xk, yk)), None)
        written.append(plot_map(df, xk, yk, qname, out / "efficiency_map.png", by=byk, cmap="magma",
                                contour_levels=(0.1, 0.3, 0.5, 0.7, 0.9),
                                title="momentum-transfer efficiency F_z / beam thrust"))
        return written
    for q in qs:
        if kind == "hist" or (kind == "auto" and not numeric and not x):
            written.append(plot_hist(df, q, out / f"hist_{_safe(q)}.png", by=by))
            continue
        xk = x or (numeric[0] if numeric else None)
        yk = y or (numeric[1] if len(numeric) > 1 and kind != "line" else None)
        byk = by or (categorical[0] if categorical and kind != "line" else None)
        if kind == "map" and not yk:
            raise IonShepherdError("--kind map: needs two parameters (--x and --y, or a sweep with two grids)")
        if xk is None:
            raise IonShepherdError("--x: this sweep has no numeric grid parameter; use --kind hist")
        if yk and kind != "line":
            written.append(plot_map(df, xk, yk, q, out / f"map_{_safe(q)}.png", by=byk))
        else:
            written.append(plot_line(df, xk, q, out / f"line_{_safe(q)}.png"))
        if kind == "auto" and rnd and grid:
            few = next((k for k in grid if df[k].nunique() <= 6), None)
            written.append(plot_hist(df, q, out / f"hist_{_safe(q)}.png", by=by or few))
    return written
