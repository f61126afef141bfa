"""Scenario files: TOML in, validated values out.

A scenario is a TOML file of tables (``[beam]``, ``[target]``, ``[pose]``, ``[orbit]``...).
Each command reads the tables it needs through :class:`Section`, whose accessors check type,
finiteness, sign and range, and raise :class:`~ionshepherd.errors.ScenarioError` naming the file,
the table and the key, with what is expected.  Unknown keys are refused (with the nearest known key
suggested), so that a typo never silently falls back to a default.

The keys of every table are documented in ``docs/scenario.md``.
"""

from __future__ import annotations

import difflib
import math
import os
import stat
import tomllib
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..errors import ScenarioError
from .atomic import file_kind

__all__ = ["Scenario", "Section", "load_scenario", "REQUIRED"]


class _Required:
    def __repr__(self) -> str:  # pragma: no cover - cosmetic
        return "REQUIRED"


#: Sentinel default meaning "the key must be present".
REQUIRED: Any = _Required()


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, list):
        return f"a list of {len(value)} items"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def _first_non_number(value):
    """The first element of a (nested) list that is not an int or a float (a bool, a string, a table), or
    None; a number alone (not a list) is left to the shape check."""
    if isinstance(value, (list, tuple)):
        for v in value:
            bad = _first_non_number(v) if isinstance(v, (list, tuple)) else (
                None if isinstance(v, (int, float)) and not isinstance(v, bool) else v)
            if bad is not None:
                return bad
        return None
    if isinstance(value, bool) or isinstance(value, str) or isinstance(value, dict):
        return value
    return None


class Section:
    """One table of a scenario, with validating accessors.

    Parameters
    ----------
    data : dict
        The table's key/value pairs, as parsed from TOML.
    name : str
        Table name as written in the file (``"beam"``, ``"target.parts"``...).
    source : str, optional
        File the table came from, for error messages.
    """

    def __init__(self, data: dict[str, Any] | None, name: str, source: str | None = None):
        self.data = dict(data or {})
        self.name = name
        self.source = source

    # -- basics -----------------------------------------------------------------------------
    def where(self, key: str | None = None) -> str:
        return f"[{self.name}] {key}" if key else f"[{self.name}]"

    def error(self, key: str | None, problem: str, fix: str | None = None) -> ScenarioError:
        """Build a :class:`ScenarioError` for ``key`` of this table."""
        return ScenarioError(self.where(key), problem, fix, self.source)

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def keys(self) -> Iterable[str]:
        return self.data.keys()

    def raw(self, key: str, default: Any = REQUIRED) -> Any:
        if key in self.data:
            return self.data[key]
        if default is REQUIRED:
            raise self.error(key, "missing", "add this key to the table")
        return default

    def check_unknown(self, allowed: Iterable[str]) -> None:
        """Refuse keys not in ``allowed``, suggesting the closest known key."""
        allowed = list(allowed)
        for key in self.data:
            if key not in allowed:
                close = difflib.get_close_matches(key, allowed, n=1)
                hint = f"did you mean {close[0]!r}?" if close else "one of " + ", ".join(sorted(allowed))
                raise self.error(key, "unknown key", hint)

    def require_one_of(self, *keys: str) -> str:
        """Return the one key of ``keys`` present; error if none or several are."""
        present = [k for k in keys if k in self.data]
        if len(present) != 1:
            got = "none" if not present else " and ".join(present)
            raise self.error(None, f"give exactly one of {', '.join(keys)} (got {got})")
        return present[0]

    # -- scalars ----------------------------------------------------------------------------
    def float(
        self,
        key: str,
        default: Any = REQUIRED,
        *,
        unit: str = "",
        positive: bool = False,
        nonnegative: bool = False,
        min: float | None = None,
        max: float | None = None,
    ) -> float:
        """A finite real number, with optional sign and range checks."""
        if key not in self.data:
            if default is REQUIRED:
                raise self.error(key, "missing", f"a number{' in ' + unit if unit else ''}")
            return default
        return self._check_float(key, self.data[key], unit, positive, nonnegative, min, max)

    def _check_float(self, key, value, unit, positive, nonnegative, min, max) -> float:
        u = f" ({unit})" if unit else ""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"got {_type_name(value)}", f"a number{u}")
        value = float(value)
        if not math.isfinite(value):
            raise self.error(key, f"got {value!r}", f"a finite number{u}")
        if positive and value <= 0:
            raise self.error(key, f"got {value!r}", f"a positive number{u}")
        if nonnegative and value < 0:
            raise self.error(key, f"got {value!r}", f"zero or a positive number{u}")
        if min is not None and value < min:
            raise self.error(key, f"got {value!r}", f"a number >= {min}{u}")
        if max is not None and value > max:
            raise self.error(key, f"got {value!r}", f"a number <= {max}{u}")
        return value

    def int(self, key: str, default: Any = REQUIRED, *, min: int | None = None, max: int | None = None) -> int:
        """An integer, with an optional range."""
        if key not in self.data:
            if default is REQUIRED:
                raise self.error(key, "missing", "an integer")
            return default
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise self.error(key, f"got {_type_name(value)}", "an integer")
        if min is not None and value < min:
            raise self.error(key, f"got {value}", f"an integer >= {min}")
        if max is not None and value > max:
            raise self.error(key, f"got {value}", f"an integer <= {max}")
        return int(value)

    def str(self, key: str, default: Any = REQUIRED, *, choices: Sequence[str] | None = None) -> str:
        """A string, optionally one of ``choices``."""
        if key not in self.data:
            if default is REQUIRED:
                raise self.error(key, "missing", "one of " + ", ".join(map(repr, choices)) if choices else "a string")
            return default
        value = self.data[key]
        if not isinstance(value, str):
            raise self.error(key, f"got {_type_name(value)}", "a string")
        if choices is not None and value not in choices:
            raise self.error(key, f"got {value!r}", "one of " + ", ".join(map(repr, choices)))
        return value

    def names(self, key: str, choices: Sequence[str], default: Any = REQUIRED) -> list:
        """A list of distinct names from ``choices`` (one name alone stands for a list of one)."""
        raw = self.raw(key, default)
        if isinstance(raw, str):
            raw = [raw]
        if not (isinstance(raw, list) and raw and all(isinstance(v, str) and v in choices for v in raw)
                and len(set(raw)) == len(raw)):
            raise self.error(key, f"got {raw!r}", "a list of distinct names from " + ", ".join(map(repr, choices)))
        return list(raw)

    def bool(self, key: str, default: Any = REQUIRED) -> bool:
        """``true`` or ``false``."""
        if key not in self.data:
            if default is REQUIRED:
                raise self.error(key, "missing", "true or false")
            return default
        value = self.data[key]
        if not isinstance(value, bool):
            raise self.error(key, f"got {_type_name(value)}", "true or false")
        return value

    # -- arrays -----------------------------------------------------------------------------
    def array(
        self,
        key: str,
        default: Any = REQUIRED,
        *,
        shape: tuple[int | None, ...] | None = None,
        unit: str = "",
        positive: bool = False,
        nonnegative: bool = False,
    ) -> np.ndarray:
        """A (nested) list of finite numbers as a float array, checked against ``shape``.

        ``None`` in ``shape`` means "any length" along that axis.
        """
        if key not in self.data:
            if default is REQUIRED:
                raise self.error(key, "missing", self._shape_text(shape, unit))
            return default
        value = self.data[key]
        bad = _first_non_number(value)
        if bad is not None:  # np.asarray would take "7" as 7.0 and true as 1.0
            raise self.error(key, f"holds {_type_name(bad)} among its numbers", self._shape_text(shape, unit))
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise self.error(key, f"got {_type_name(value)}", self._shape_text(shape, unit)) from None
        if shape is not None:
            ok = arr.ndim == len(shape) and all(s is None or s == n for s, n in zip(shape, arr.shape))
            if not ok:
                raise self.error(key, f"got an array of shape {arr.shape}", self._shape_text(shape, unit))
        if not np.all(np.isfinite(arr)):
            raise self.error(key, "contains NaN or infinity", "finite numbers")
        if positive and np.any(arr <= 0):
            raise self.error(key, "contains a value <= 0", "positive numbers")
        if nonnegative and np.any(arr < 0):
            raise self.error(key, "contains a negative value", "numbers >= 0")
        return arr

    def inertia(self, key: str) -> np.ndarray:
        """A body's inertia, kg m^2: three principal moments ``[Ixx, Iyy, Izz]`` (returned as they are, (3,))
        or a 3 x 3 matrix ((3, 3)), symmetric and positive definite, its principal moments meeting the
        triangle inequality (I1 + I2 >= I3: a real mass distribution; to 1e-9 of the largest)."""
        v = self.raw(key)
        principal = isinstance(v, list) and bool(v) and not isinstance(v[0], list)
        if principal:
            I = np.diag(self.array(key, shape=(3,), unit="kg m^2", positive=True))
        else:
            I = self.array(key, shape=(3, 3), unit="kg m^2")
            if not np.allclose(I, I.T, rtol=1e-9, atol=1e-12 * float(np.abs(I).max())):
                raise self.error(key, "is not symmetric", "a symmetric 3 x 3 inertia matrix, kg m^2")
        moments = np.linalg.eigvalsh(0.5 * (I + I.T))
        if moments[0] <= 0:
            raise self.error(key, "is not positive definite", "positive principal moments, kg m^2")
        if moments[0] + moments[1] < moments[2] * (1 - 1e-9):
            raise self.error(key, f"has principal moments {[float(f'{m:.6g}') for m in moments]}, which no body has "
                             "(the two smaller sum to less than the largest)", "moments with I1 + I2 >= I3, kg m^2")
        return np.diag(I).copy() if principal else I

    @staticmethod
    def _shape_text(shape, unit) -> str:
        u = f" in {unit}" if unit else ""
        if shape is None:
            return f"numbers{u}"
        if len(shape) == 1:
            n = shape[0]
            return f"a list of {n if n is not None else 'any number of'} numbers{u}"
        dims = " x ".join("N" if s is None else str(s) for s in shape)
        return f"a {dims} nested list of numbers{u}"

    def section(self, key: str, default: Any = REQUIRED) -> "Section":
        """A sub-table."""
        if key not in self.data:
            if default is REQUIRED:
                raise self.error(key, "missing table", f"a [{self.name}.{key}] table")
            return Section(default, f"{self.name}.{key}", self.source)
        value = self.data[key]
        if not isinstance(value, dict):
            raise self.error(key, f"got {_type_name(value)}", "a table")
        return Section(value, f"{self.name}.{key}", self.source)

    def sections(self, key: str) -> list["Section"]:
        """An array of tables (``[[target.parts]]``)."""
        value = self.raw(key)
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(key, f"got {_type_name(value)}", f"one or more [[{self.name}.{key}]] tables")
        return [Section(v, f"{self.name}.{key}[{i}]", self.source) for i, v in enumerate(value)]

    def path(self, key: str, default: Any = REQUIRED, *, must_exist: bool = True) -> Path:
        """A file path, relative paths taken from the scenario file's folder."""
        value = self.str(key, default)
        if value is default and default is not REQUIRED:
            return default
        p = Path(value).expanduser()
        if not p.is_absolute() and self.source:
            p = Path(self.source).resolve().parent / p
        if must_exist and not p.exists():
            raise self.error(key, f"file {str(p)!r} not found", "the path of an existing file, relative to the scenario")
        return p


class Scenario:
    """A parsed scenario file: a mapping of table name to :class:`Section`.

    Parameters
    ----------
    data : dict
        Parsed TOML.
    source : str, optional
        File name, for error messages and relative paths.
    """

    def __init__(self, data: dict[str, Any], source: str | None = None):
        self.data = data
        self.source = source

    def __contains__(self, name: str) -> bool:
        return name in self.data

    def table(self, name: str, required: bool = True) -> Section:
        """The table ``name``; a missing required table is an error naming it."""
        if name not in self.data:
            if required:
                raise ScenarioError(f"[{name}]", "missing table", f"a [{name}] table", self.source)
            return Section({}, name, self.source)
        value = self.data[name]
        if not isinstance(value, dict):
            raise ScenarioError(f"[{name}]", f"got {_type_name(value)}", "a table", self.source)
        return Section(value, name, self.source)

    def check_tables(self, allowed: Iterable[str]) -> None:
        """Refuse top-level tables that no command reads (typos such as ``[beem]``)."""
        allowed = list(allowed)
        for key in self.data:
            if key not in allowed:
                close = difflib.get_close_matches(key, allowed, n=1)
                hint = f"did you mean [{close[0]}]?" if close else "one of " + ", ".join(f"[{a}]" for a in allowed)
                raise ScenarioError(f"[{key}]", "unknown table", hint, self.source)


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read a TOML scenario file.

    The path is checked with :func:`os.stat` before it is opened: a folder, a FIFO (which would block
    the read for ever), a device or a socket is refused at once.

    Raises
    ------
    ScenarioError
        If the file is missing, not a regular file, unreadable or not valid TOML (the message gives
        the line).
    """
    p = Path(path)
    fix = "the path of a scenario .toml file"
    try:
        st = os.stat(p)
        if not stat.S_ISREG(st.st_mode):
            raise ScenarioError("file", f"{str(p)!r} is {file_kind(st.st_mode)}, not a regular file", fix)
        text = p.read_bytes()
    except (FileNotFoundError, NotADirectoryError):
        raise ScenarioError("file", f"{str(p)!r} not found", fix) from None
    except OSError as exc:
        raise ScenarioError("file", f"cannot read {str(p)!r}: {exc.strerror or exc}",
                            "a scenario file you can read (check its permissions and its name)") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise ScenarioError("file", f"{str(p)!r} is not UTF-8 text", "a TOML scenario file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("file", f"{str(p)!r} is not valid TOML: {exc}") from None
    return Scenario(data, str(p))
