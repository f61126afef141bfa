"""numba's ``njit(cache=True)`` with a cache key that follows every kernel a compiled function calls.

The compiled paths (:mod:`ionshepherd.orbit.compiled`, :mod:`ionshepherd.beam.force.compiled`,
:mod:`ionshepherd.mission.campaign.compiled`, the outline and clipping kernels) compile the project's
kernels *as they are*: a function's global names are re-bound to the compiled versions of the kernels
it calls (``types.FunctionType(fn.__code__, globals | bound)``).  numba keys its disk cache on the
source file that holds a function's code (its modification time and size) and on the function's
qualified name, and the machine code of the kernels a function calls is linked into its own cache
entry.  So when a kernel in *another* file is edited, say ``orbit/relative.py``, the cached right-hand
side of ``orbit/compiled.py`` that calls it keeps the old code (reproduced with two small files: the
cached caller went on returning the old kernel's value).  A fresh install compiles everything, but a
working copy that is edited goes on running stale code.

:func:`njit_cached` gives each compiled function a qualified name that ends in a hash of its own code
object, the constants and modules it names, and the keys of the compiled functions it calls, so an
edit anywhere below a function gives it (and everything above it) a new cache entry.  Old entries are
left in ``__pycache__`` and are never loaded again.
"""

from __future__ import annotations

import hashlib
import marshal
import types

__all__ = ["njit_cached", "cache_key"]

_KEY = "_ionshepherd_cache_key"


def _value_key(value) -> str:
    """What a global or closure value contributes to the key."""
    key = getattr(value, _KEY, None)
    if key is not None:
        return key
    py_func = getattr(value, "py_func", None)  # a numba dispatcher compiled elsewhere
    if py_func is not None:
        return cache_key(py_func)
    if isinstance(value, types.ModuleType):
        return "module " + value.__name__
    if isinstance(value, (bool, int, float, complex, str, bytes, tuple, type(None))):
        return f"{type(value).__name__} {value!r}"
    if callable(value):  # math.exp, min, an external function: named, not hashed
        return f"callable {getattr(value, '__module__', '')}.{getattr(value, '__qualname__', repr(value))}"
    return type(value).__name__


def _names(code) -> set[str]:
    """The global names a code object and its nested code objects refer to."""
    names = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            names |= _names(c)
    return names


def cache_key(fn, bound: dict | None = None) -> str:
    """A hash of ``fn``'s code, of the globals it names (``bound`` overriding its module's) and of its closure."""
    g = dict(fn.__globals__)
    if bound:
        g.update(bound)
    h = hashlib.sha1(marshal.dumps(fn.__code__))
    for name in sorted(_names(fn.__code__)):
        if name in g:
            h.update(f"\0{name}={_value_key(g[name])}".encode())
    for cell in fn.__closure__ or ():
        try:
            h.update(f"\0cell={_value_key(cell.cell_contents)}".encode())
        except ValueError:  # an empty cell
            pass
    return h.hexdigest()[:16]


def njit_cached(fn, qualname: str | None = None, *, inline: bool = False, **bound):
    """``numba.njit(cache=True)(fn)``, ``fn``'s global names re-bound to ``bound`` (the compiled kernels it
    calls), cached under ``qualname`` (default ``fn``'s) plus the hash :func:`cache_key`.  ``inline``:
    numba inlines ``fn`` into its callers at the IR level (``inline="always"``)."""
    import numba

    key = cache_key(fn, bound)
    if inline:  # its callers' machine code holds its body: the key says so
        key = hashlib.sha1(f"{key} inline".encode()).hexdigest()[:16]
    g = dict(fn.__globals__)
    g.update(bound)
    new = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    new.__qualname__ = f"{qualname or fn.__qualname__}_{key}"
    dispatcher = numba.njit(cache=True, inline="always" if inline else "never")(new)
    setattr(dispatcher, _KEY, key)
    return dispatcher
