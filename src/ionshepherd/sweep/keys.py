"""Dotted keys into nested tables: ``"pose.krylov_deg[1]"``, ``"impulse_Ns.saved"``, ``"profile[0].k_ac"``.

A sweep names the scenario keys it varies and the result values it keeps by such paths;
:func:`parse_key` splits one, :func:`get_path` reads one, :func:`set_path` writes one (replacing the
value, adding a draw to it or scaling it), :func:`to_python` turns numpy values into plain Python.
"""

from __future__ import annotations

import difflib
import math
import re
from typing import Any, Sequence

import numpy as np

from ..errors import IonShepherdError

__all__ = ["parse_key", "get_path", "set_path", "format_path", "to_python", "finite_json", "is_number"]

_SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_\-]*)((?:\[\d+\])*)$")


def parse_key(key: str) -> tuple[Any, ...]:
    """``"pose.krylov_deg[1]"`` -> ``("pose", "krylov_deg", 1)``; ``"profile[0].k_ac"`` -> ``("profile", 0, "k_ac")``.

    Raises
    ------
    ValueError
        If ``key`` is not dotted names with optional ``[index]`` suffixes.
    """
    if not isinstance(key, str) or not key:
        raise ValueError(f"got {key!r}; expected a dotted name such as 'pose.krylov_deg[1]'")
    out: list[Any] = []
    for seg in key.split("."):
        m = _SEGMENT.match(seg)
        if not m:
            raise ValueError(f"{key!r}: segment {seg!r} is not a name with optional [index] suffixes")
        out.append(m.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return tuple(out)


def get_path(obj: Any, path: str | Sequence[Any]) -> Any:
    """The value at a dotted ``path`` in nested dicts and lists; a clear KeyError when it is absent."""
    parts = parse_key(path) if isinstance(path, str) else tuple(path)
    cur = obj
    for i, p in enumerate(parts):
        here = format_path(parts[:i]) or "the result"
        if isinstance(p, int):
            if not isinstance(cur, (list, tuple)) or p >= len(cur):
                n = len(cur) if isinstance(cur, (list, tuple)) else None
                raise KeyError(f"{format_path(parts)}: {here} is " +
                               (f"a list of {n}" if n is not None else "not a list"))
            cur = cur[p]
        else:
            if not isinstance(cur, dict) or p not in cur:
                keys = sorted(cur) if isinstance(cur, dict) else []
                close = difflib.get_close_matches(p, keys, n=1)
                hint = f"did you mean {close[0]!r}?" if close else ("keys there: " + ", ".join(keys[:20]) if keys
                                                                    else f"{here} is not a table")
                raise KeyError(f"{format_path(parts)}: no {p!r} in {here} ({hint})")
            cur = cur[p]
    return cur


def format_path(parts: Sequence[Any]) -> str:
    """``("pose", "krylov_deg", 1)`` -> ``"pose.krylov_deg[1]"`` (the inverse of :func:`parse_key`)."""
    s = ""
    for p in parts:
        s += f"[{p}]" if isinstance(p, int) else (("." if s else "") + p)
    return s


def set_path(d: dict, parts: tuple, value: Any, mode: str, key: str) -> None:
    """Write ``value`` at ``parts`` in ``d`` (in place): ``mode`` ``"set"`` replaces, ``"add"`` adds, ``"scale"`` multiplies.

    Missing tables on the way are created; a missing list element is an error naming ``key``.
    """
    cur: Any = d
    for i, p in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        if isinstance(p, int):
            if not isinstance(cur, list) or p >= len(cur):
                raise IonShepherdError(f"parameter {key!r}: {format_path(parts[:i + 1])} is not in the base scenario")
            if not isinstance(cur[p], (list, dict)):
                raise IonShepherdError(f"parameter {key!r}: {format_path(parts[:i + 1])} is not a list or table")
            cur = cur[p]
        else:
            if p not in cur:
                if isinstance(nxt, int):
                    raise IonShepherdError(f"parameter {key!r}: {format_path(parts[:i + 1])} is not in the base "
                                           "scenario, so it cannot be indexed")
                cur[p] = {}
            cur = cur[p]
    last = parts[-1]
    if isinstance(last, int):
        if not isinstance(cur, list) or last >= len(cur):
            raise IonShepherdError(f"parameter {key!r}: index {last} is outside the base scenario's list")
        old = cur[last]
    else:
        if not isinstance(cur, dict):
            raise IonShepherdError(f"parameter {key!r}: {format_path(parts[:-1])} is not a table")
        old = cur.get(last)
    if mode != "set":
        value = _combine(old, value, mode, key)
    cur[last] = value


def _combine(old, draw, mode, key):
    if old is None:
        raise IonShepherdError(f"parameter {key!r}: mode = {mode!r} needs a base value, and the base scenario has none")
    a = np.asarray(old, dtype=float)
    b = np.asarray(draw, dtype=float)
    if b.shape not in ((), a.shape):
        raise IonShepherdError(f"parameter {key!r}: a draw of shape {b.shape} for a base value of shape {a.shape}")
    r = a + b if mode == "add" else a * b
    return to_python(r)


def to_python(v: Any) -> Any:
    """numpy arrays and scalars (also inside lists and dicts) as plain Python lists and numbers."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, (list, tuple)):
        return [to_python(x) for x in v]
    if isinstance(v, dict):
        return {k: to_python(x) for k, x in v.items()}
    return v


def finite_json(obj: Any) -> Any:
    """:func:`to_python`, with NaN and infinity as None (JSON has neither)."""
    if isinstance(obj, dict):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_json(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return to_python(obj)


def is_number(x: Any) -> bool:
    """A finite int or float (not a bool)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
