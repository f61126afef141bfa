"""Dotted keys: parse, read (issue 8)."""

from __future__ import annotations

import pytest

from ionshepherd import sweep as S


def test_parse_key_and_get_path():
    assert S.parse_key("pose.krylov_deg[1]") == ("pose", "krylov_deg", 1)
    assert S.parse_key("profile[0].k_ac") == ("profile", 0, "k_ac")
    assert S.get_path({"a": {"b": [1, [2, 3]]}}, "a.b[1][0]") == 2
    with pytest.raises(KeyError, match="did you mean 'force_N'"):
        S.get_path({"force_N": [1, 2, 3]}, "forceN[2]")
    with pytest.raises(KeyError, match="a list of 3"):
        S.get_path({"force_N": [1, 2, 3]}, "force_N[3]")
    with pytest.raises(ValueError):
        S.parse_key("pose..x")
