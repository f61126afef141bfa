"""Campaign checkpoints: the state of a campaign in an ``.npz`` file, written atomically, tied to its scenario.

A checkpoint records a SHA-256 of the parsed scenario and the mode (:func:`scenario_hash`) and is
refused for a different one; the campaign resumes from it bit for bit (it is integrated in
independent segments, see :mod:`ionshepherd.mission.campaign`).
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
import zipfile
from pathlib import Path

import numpy as np

from ..errors import ScenarioError
from ..mission.campaign import CampaignState
from .atomic import atomic_path, check_output_file, file_kind
from .scenario import Scenario

__all__ = ["scenario_hash", "write_checkpoint", "read_checkpoint", "check_checkpoint_target"]

#: The first bytes of a zip file, hence of an ``.npz``.
_NPZ_MAGIC = b"PK\x03\x04"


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


def _stat_or_none(p: Path) -> os.stat_result | None:
    try:
        return os.stat(p)
    except (FileNotFoundError, NotADirectoryError):
        return None


def _checkpoint_digest(p: Path) -> str | None:
    """The scenario digest the regular file ``p`` was written for, or None if it is not a checkpoint.

    Only a zip file (``.npz``) is handed to :func:`numpy.load`; a scenario, a text or anything else
    is recognised by its first bytes.
    """
    with open(p, "rb") as fh:
        if fh.read(len(_NPZ_MAGIC)) != _NPZ_MAGIC:
            return None
    try:
        with np.load(p, allow_pickle=False) as d:
            return str(d["_scenario_sha256"]) if "_scenario_sha256" in d.files else None
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None


def read_checkpoint(path: str | Path, digest: str) -> CampaignState:
    """The campaign state of the checkpoint at ``path``; refused unless it was written for ``digest``.

    A missing, damaged (truncated, not an ``.npz``, arrays missing) or non-regular file (a folder, a
    FIFO: checked before it is opened) is a :class:`~ionshepherd.errors.ScenarioError` naming it.
    """
    p = Path(path)
    st = _stat_or_none(p)
    if st is None:
        raise ScenarioError("--resume", f"checkpoint {str(p)!r} not found", "the --checkpoint file of an earlier run")
    if not stat.S_ISREG(st.st_mode):
        raise ScenarioError("--resume", f"checkpoint {str(p)!r} is {file_kind(st.st_mode)}, not a checkpoint file",
                            "the --checkpoint file (.npz) of an earlier run")
    damaged = ("a file written by --checkpoint; if it is damaged, start afresh without --resume "
               "(with a new --checkpoint file)")
    with open(p, "rb") as fh:
        if fh.read(len(_NPZ_MAGIC)) != _NPZ_MAGIC:
            raise ScenarioError("--resume", f"{str(p)!r} is not a checkpoint (not an .npz file)", damaged)
    try:
        with np.load(p, allow_pickle=False) as d:
            data = {k: d[k] for k in d.files}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise ScenarioError("--resume", f"cannot read checkpoint {str(p)!r} ({type(exc).__name__}: "
                            f"{str(exc).splitlines()[0] if str(exc) else 'damaged'})", damaged) from None
    if str(data.get("_scenario_sha256")) != digest:
        raise ScenarioError("--resume", f"checkpoint {str(p)!r} was written for another scenario or mode",
                            "resume with the same scenario file and mode, or start afresh without --resume")
    try:
        return CampaignState.from_arrays(data)
    except (KeyError, ValueError, TypeError, IndexError) as exc:
        raise ScenarioError("--resume", f"checkpoint {str(p)!r} is damaged ({type(exc).__name__}: {exc})",
                            damaged) from None


def check_checkpoint_target(path: str | Path, digest: str, overwrite: bool = False) -> None:
    """Refuse to start a fresh campaign over an existing file that is not this scenario's checkpoint.

    A file that is not an ionshepherd checkpoint (a scenario, anything else) is never replaced, with
    ``overwrite`` or without; a checkpoint of this scenario and mode is replaced; a checkpoint of
    another scenario or mode only with ``overwrite`` (``--overwrite``).  Then the destination is
    checked as any output (:func:`~ionshepherd.io.atomic.check_output_file`: the name fits, the folder
    takes a new file), before the campaign runs.
    """
    p = Path(path)
    st = _stat_or_none(p)
    if st is not None:
        if not stat.S_ISREG(st.st_mode):
            raise ScenarioError("--checkpoint", f"{str(p)!r} is {file_kind(st.st_mode)}, not a checkpoint file",
                                "a file name for the checkpoint (.npz)")
        found = _checkpoint_digest(p)
        if found is None:
            raise ScenarioError("--checkpoint", f"{str(p)!r} exists and is not a checkpoint (an ionshepherd "
                                "campaign .npz); it is never replaced", "a new file name for the checkpoint (.npz)")
        if found != digest and not overwrite:
            raise ScenarioError("--checkpoint", f"{str(p)!r} is a checkpoint of another scenario or mode",
                                "--resume with that scenario and mode, a new file name, or --overwrite to replace "
                                "that checkpoint")
    check_output_file(p)
