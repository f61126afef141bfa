"""numba's disk cache follows the kernels a compiled function calls (``ionshepherd._jit``).

numba keys a cached function on the file that holds its code; the machine code of the kernels it
calls is linked into that entry.  Without the key of :func:`ionshepherd._jit.njit_cached`, editing a
kernel in another file left its callers' cached code stale (found by running the campaign's compiled
right-hand side after editing ``beam/force/table.py``).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from ionshepherd._jit import cache_key

numba = pytest.importorskip("numba")


def _g1(x):
    return x


def _g2(x):
    return 2.0 * x


def _f(x):
    return _g(x) + _SCALE  # noqa: F821 - bound below


def test_key_follows_the_called_kernel_and_the_constants():
    from ionshepherd._jit import njit_cached

    g1, g2 = njit_cached(_g1), njit_cached(_g2)
    k1 = cache_key(_f, {"_g": g1, "_SCALE": 1.0})
    assert k1 == cache_key(_f, {"_g": g1, "_SCALE": 1.0})  # deterministic: the same code gives the same entry
    assert k1 != cache_key(_f, {"_g": g2, "_SCALE": 1.0})  # another kernel below
    assert k1 != cache_key(_f, {"_g": g1, "_SCALE": 2.0})  # another constant
    f = njit_cached(_f, _g=g2, _SCALE=1.0)
    assert f(3.0) == 7.0


def test_an_inlined_kernel_has_its_own_key_and_the_same_value():
    """A kernel numba inlines into its callers (``inline=True``) is another cache entry for them."""
    from ionshepherd._jit import njit_cached

    g, g_inline = njit_cached(_g2), njit_cached(_g2, inline=True)
    assert g.py_func.__qualname__ != g_inline.py_func.__qualname__
    assert cache_key(_f, {"_g": g, "_SCALE": 1.0}) != cache_key(_f, {"_g": g_inline, "_SCALE": 1.0})
    assert njit_cached(_f, _g=g_inline, _SCALE=1.0)(3.0) == 7.0


def test_an_edited_kernel_in_another_file_is_recompiled(tmp_path):
    """Two processes with numba's disk cache: the caller is cached, then its callee's file is edited."""
    (tmp_path / "kern.py").write_text("def g(x):\n    return x + 1.0\n")
    (tmp_path / "caller.py").write_text(textwrap.dedent("""
        from ionshepherd._jit import njit_cached
        import kern

        def f(x):
            return g(x) * 2.0

        F = njit_cached(f, g=njit_cached(kern.g))
        print(F(1.0))
        """))
    run = [sys.executable, str(tmp_path / "caller.py")]
    assert subprocess.run(run, capture_output=True, text=True, check=True, cwd=tmp_path).stdout.split() == ["4.0"]
    assert list(tmp_path.glob("__pycache__/caller.*.nbi")), "the caller was not cached"
    (tmp_path / "kern.py").write_text("def g(x):\n    return x + 100.0\n")
    assert subprocess.run(run, capture_output=True, text=True, check=True, cwd=tmp_path).stdout.split() == ["202.0"]
