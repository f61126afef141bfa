"""Campaign benchmarks: the averaged model on Bombardelli & Pelaez (2011)'s 310-day reference case
(target < 5 s) and the resolved model on seed 000's 100-day campaign (target < 2 min on one core).

Both are timed on one core (benchmarks/run.py pins the BLAS threads), with the figures that show
what was computed: the reference case's three numbers, and the resolved campaign's duration and
impulses against the averaged model's on the same scenario.
"""

from __future__ import annotations

import time
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(quick: bool) -> dict:
    from ionshepherd.io.scenarios import read_campaign
    from ionshepherd.io.scenario import load_scenario
    from ionshepherd.mission.campaign import run_campaign, with_changes

    out: dict = {}
    ref = read_campaign(load_scenario(EXAMPLES / "bombardelli2011.toml")).case
    t0 = time.perf_counter()
    r = run_campaign(ref)
    out["averaged_reference_case_s"] = time.perf_counter() - t0
    s = r.summary()
    out["averaged_reference_days"] = s["duration_days"]
    out["averaged_reference_delta_v_m_s"] = s["delta_v_m_s"]
    out["averaged_reference_compensation_mN"] = 1e3 * s["compensator"]["max_compensation_thrust_N"]
    out["averaged_reference_nfev"] = r.nfev

    case = read_campaign(load_scenario(EXAMPLES / "seed000_campaign.toml")).case
    avg = run_campaign(case)
    if quick:  # ten days from the top, against the averaged model over the same ten days
        case = with_changes(case, max_duration_s=10 * 86400.0)
        avg = run_campaign(case)
    t0 = time.perf_counter()
    res = run_campaign(case, mode="resolved")
    out["resolved_seed000_s"] = time.perf_counter() - t0
    out["resolved_seed000_simulated_days"] = res.duration_s / 86400
    out["resolved_seed000_status"] = res.status
    out["resolved_seed000_nfev"] = res.nfev
    sa, sr = avg.summary(), res.summary()
    out["averaged_seed000_days"] = sa["duration_days"]
    out["resolved_seed000_final_altitude_km"] = sr["final_altitude_km"]
    out["averaged_seed000_final_altitude_km"] = sa["final_altitude_km"]
    for k in ("main", "compensation", "control_z"):
        out[f"{k}_impulse_averaged_kNs"] = sa["impulse_Ns"][k] / 1e3
        out[f"{k}_impulse_resolved_kNs"] = sr["impulse_Ns"][k] / 1e3
    out["resolved_max_offset_m"] = max(sr["relative_position"]["offset_max_m"])
    return out


if __name__ == "__main__":
    import sys

    for k, v in run("--quick" in sys.argv).items():
        print(f"{k:45s} {v}")
