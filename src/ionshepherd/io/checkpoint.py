"""Campaign checkpoints: the state of a campaign in an ``.npz`` file, written atomically, tied to its scenario.

A checkpoint records a SHA-256 of the parsed scenario and the mode (:func:`scenario_hash`) and is
refused for a different one; the campaign resumes from it bit for bit (it is integrated in
independent segments, see :mod:`ionshepherd.mission.campaign`).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from ..errors import ScenarioError
from ..mission.campaign import CampaignState
from .atomic import atomic_path
from .scenario import Scenario

__all__ = ["scenario_hash", "write_checkpoint", "read_checkpoint", "check_checkpoint_target"]


def scenario_hash(sc: Scenario, mode: str) -> str:
    """SHA-256 of the parsed scenario (canonical JSON) and the mode: a checkpoint belongs to one campaign."""
    text = json.dumps(sc.data, sort_keys=True, default=str) + "|" + mode
    return hashlib.sha256(text.encode()).hexdigest()


def write_checkpoint(path: str | Path, state: CampaignState, digest: str) -> Path:
    """Write the state atomically as ``.npz`` (the previous checkpoint stays intact until the move)."""
    arrays = state.to_arrays()
    arrays["_scenario_sha256"] = np.array(digest)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
    return Path(path)


def read_checkpoint(path: str | Path, digest: str) -> CampaignState:
    """The campaign state of the checkpoint at ``path``; refused unless it was written for ``digest``."""
    p = Path(path)
    if not p.exists():
        raise ScenarioError("--resume", f"checkpoint {str(p)!r} not found", "the --checkpoint file of an earlier run")
    try:
        with np.load(p, allow_pickle=False) as d:
            data = {k: d[k] for k in d.files}
    except (OSError, ValueError) as exc:
        raise ScenarioError("--resume", f"cannot read checkpoint {str(p)!r}: {exc}", "a file written by --checkpoint") from None
    if str(data.get("_scenario_sha256")) != digest:
        raise ScenarioError("--resume", f"checkpoint {str(p)!r} was written for another scenario or mode",
                            "resume with the same scenario file and mode, or start afresh without --resume")
    return CampaignState.from_arrays(data)


def check_checkpoint_target(path: str | Path, digest: str, overwrite: bool = False) -> None:
    """Refuse to start a fresh campaign over an existing file that is not this scenario's checkpoint.

    An existing ``FILE`` is replaced only when it is an ionshepherd checkpoint written for the same
    scenario and mode, or when ``overwrite`` (``--overwrite``) is given.
    """
    p = Path(path)
    if overwrite or not p.exists():
        return
    if p.is_dir():
        raise ScenarioError("--checkpoint", f"{str(p)!r} is a directory", "a file name for the checkpoint (.npz)")
    ok = False
    try:
        with np.load(p, allow_pickle=False) as d:
            ok = "_scenario_sha256" in d.files and str(d["_scenario_sha256"]) == digest
    except Exception:  # not an .npz (a scenario, anything else): refuse below
        ok = False
    if not ok:
        raise ScenarioError("--checkpoint", f"{str(p)!r} exists and is not a checkpoint of this scenario and mode",
                            "a new file name, --resume to continue it, or --overwrite to replace it")
