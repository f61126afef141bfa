"""Figures of ``ionshepherd simulate``: one series of the relative motion against time (seed 000, figs. 5, 6)."""

from __future__ import annotations

from pathlib import Path

from ...orbit.simulate import SimulationResult
from . import pyplot, save_figure

__all__ = ["plot_series", "plot_simulation"]


def plot_series(res: SimulationResult, path: Path, *, axis: int = 2, quantity: str = "offset",
                shepherd_mass_kg: float = 1.0, title: str = "", published_note: str = "") -> Path:
    """One series against time in orbital periods: "offset" L_i - L_n,i (m) or "control" u_i (m/s^2).

    The control acceleration is u = -F / m^s (``shepherd_mass_kg``), the seed's u_z of eq. (7).
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.6))
    tp = res.times_s / res.period_s
    name = "xyz"[axis]
    if quantity == "offset":
        ax.plot(tp, res.offsets_m[:, axis], lw=1.0)
        ax.set_ylabel(f"{name} - {name}_n, m")
    else:
        ax.plot(tp, -res.control_force_N[:, axis] / shepherd_mass_kg, lw=1.0)
        ax.set_ylabel(f"u_{name}, m/s^2")
    ax.set_xlabel("t / P")
    ax.grid(alpha=0.3)
    ax.set_title(title + (f"\n{published_note}" if published_note else ""), fontsize=9)
    return save_figure(fig, path)


def plot_simulation(case, res: SimulationResult, out_dir: Path) -> list[Path]:
    """``simulate --plot DIR``: the x, y, z offsets and u_z against time, PNG files in ``out_dir``."""
    out_dir = Path(out_dir)
    paths = [plot_series(res, out_dir / f"offset_{'xyz'[axis]}.png", axis=axis,
                         title=f"{'xyz'[axis]} offset, h = {case.altitude_m / 1e3:g} km, controller {case.controller.name}")
             for axis in range(3)]
    paths.append(plot_series(res, out_dir / "control_z.png", axis=2, quantity="control",
                             shepherd_mass_kg=case.model.shepherd.mass_kg,
                             title=f"u_z, h = {case.altitude_m / 1e3:g} km, Omega0 = {case.omega0_rad_s:.5g} rad/s"))
    return paths
