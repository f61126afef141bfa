"""Figures of ``ionshepherd campaign``: altitude, efficiency, compensator, impulses, relative position and
attitude against time and altitude."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...mission.campaign import CampaignResult
from . import pyplot, save_figure

__all__ = ["plot_campaign"]


def plot_campaign(res: CampaignResult, out_dir: str | Path, *, prefix: str = "campaign") -> list[Path]:
    """Figures against time and altitude: altitude, efficiency, compensator, impulses, relative position, attitude."""
    plt = pyplot()
    out = Path(out_dir)
    h = res.history
    days = h["time_s"] / 86400.0
    alt = h["altitude_m"] / 1e3
    paths = []

    def two(name, series, ylabel, title, logy=False):
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
        for ax, x, xl in ((axes[0], days, "time, days"), (axes[1], alt, "altitude, km")):
            for lab, y in series:
                ax.plot(x, y, lw=1.2, label=lab)
            ax.set_xlabel(xl)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if logy:
                ax.set_yscale("log")
        axes[1].invert_xaxis()
        if len(series) > 1:
            axes[0].legend(fontsize=8)
        fig.suptitle(f"{title} ({res.mode})", fontsize=10)
        paths.append(save_figure(fig, out / f"{prefix}_{name}.png"))

    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot(days, alt, lw=1.2)
    ax.set_xlabel("time, days")
    ax.set_ylabel("altitude a - R_E, km")
    ax.grid(alpha=0.3)
    ax.set_title(f"descent: {res.duration_s / 86400:.1f} days ({res.mode})", fontsize=10)
    paths.append(save_figure(fig, out / f"{prefix}_altitude.png"))
    two("efficiency", [("segment mean", h["efficiency"]), ("min", h["efficiency_min"]), ("max", h["efficiency_max"])],
        "force on debris / beam thrust", "momentum-transfer efficiency")
    two("compensator", [("compensation thrust, mN", h["compensation_thrust_N"] * 1e3),
                        ("k_ac x 10", h["k_ac"] * 10), ("plate angle / 10 deg", np.degrees(h["plate_angle_rad"]) / 10)],
        "", "compensation thruster and compensator")
    two("impulse", [("main (beam)", h["main_Ns"] / 1e3), ("compensation", h["compensation_Ns"] / 1e3),
                    ("control x+y+z", (h["control_x_Ns"] + h["control_y_Ns"] + h["control_z_Ns"]) / 1e3)],
        "cumulative impulse, kN s", "impulse per thruster")
    if res.mode == "resolved":
        om = h["offset_max_m"]
        two("relative_position", [(f"max |{c} - {c}_n|", om[:, j]) for j, c in enumerate("xyz")],
            "m", "relative position, per-segment maximum offset")
        if res.case.attitude_resolved:
            two("attitude", [("spin rate, deg/s", np.degrees(h["spin_rate_rad_s"]))], "deg/s", "debris spin rate")
    return paths
