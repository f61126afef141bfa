"""``ionshepherd.registry``: ``run_scenario(p, c).as_dict()`` is what ``ionshepherd c p --json`` prints."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from ionshepherd.cli import main
from ionshepherd.errors import IonShepherdError, ScenarioError
from ionshepherd.io.results import finite_json
from ionshepherd.io.scenario import load_scenario
from ionshepherd.registry import COMMANDS, Command, run_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: The example files each command reads (the others lack its tables).
FORCE_EXAMPLES = ["hubble.toml", "satellite_bus.toml", "seed001_camera.toml", "seed001_cylinder.toml", "upper_stage.toml"]
BUDGET_EXAMPLES = ["seed000_campaign.toml", "seed000_compensator.toml", "seed000_relative.toml"]
SIMULATE_EXAMPLES = ["seed000_relative.toml"]
CAMPAIGN_EXAMPLES = ["bombardelli2011.toml", "seed000_campaign.toml", "seed000_compensator.toml", "seed000_relative.toml",
                     "tumbling_cylinder.toml"]
#: Campaigns of more than ~5 s.
SLOW_CAMPAIGNS = {"tumbling_cylinder.toml"}


def untimed(d):
    """``d`` without the wall-clock timings (``diagnostics["time_..._s"]``), which differ from run to run."""
    if isinstance(d, dict):
        return {k: untimed(v) for k, v in d.items() if not (k.startswith("time_") and k.endswith("_s"))}
    return d


def same_json(result) -> dict:
    """``result.as_dict()`` through JSON, as the command line prints it (timings left out)."""
    return untimed(json.loads(json.dumps(result.as_dict(), allow_nan=False)))


def cli_json(capsys, argv: list[str]) -> tuple[int, dict]:
    code = main(argv)
    out = capsys.readouterr().out
    return code, untimed(json.loads(out))


def test_the_commands():
    assert list(COMMANDS) == ["force", "render", "budget", "simulate", "campaign", "camera"]
    for name, cmd in COMMANDS.items():
        assert isinstance(cmd, Command) and cmd.name == name and cmd.help
        assert callable(cmd.read) and callable(cmd.run)
        assert all(isinstance(keys, tuple) and keys for keys in cmd.tables.values())
    assert set(COMMANDS["force"].tables) == {"beam", "target", "pose", "force"}
    assert set(COMMANDS["camera"].tables) == {"beam", "target", "pose", "force", "camera", "render"}
    assert "simulation" in COMMANDS["simulate"].tables and "campaign" in COMMANDS["campaign"].tables
    assert "descent_rate_km_per_day" in COMMANDS["budget"].tables["orbit"]


@pytest.mark.parametrize("name", FORCE_EXAMPLES)
def test_force_examples(capsys, name):
    path = str(EXAMPLES / name)
    code, printed = cli_json(capsys, ["force", path, "--json"])
    assert code == 0
    assert same_json(run_scenario(path, "force")) == printed


def test_force_options_as_the_flags(capsys):
    path = str(EXAMPLES / "seed001_cylinder.toml")
    code, printed = cli_json(capsys, ["force", path, "--json", "--method", "grid", "--contour", "concave"])
    assert code == 0
    res = run_scenario(path, "force", method="grid", contour="concave")
    assert same_json(res) == printed and printed["method"] == "grid" and printed["contour"] == "concave"
    with pytest.raises(IonShepherdError, match="--method"):
        run_scenario(path, "force", method="nope")


@pytest.mark.parametrize("name", BUDGET_EXAMPLES)
def test_budget_examples(capsys, name):
    path = str(EXAMPLES / name)
    code, printed = cli_json(capsys, ["budget", path, "--json"])
    assert code == 0
    assert json.loads(json.dumps(finite_json(run_scenario(path, "budget").as_dict()))) == printed


@pytest.mark.parametrize("name", SIMULATE_EXAMPLES)
def test_simulate_examples(capsys, name):
    path = str(EXAMPLES / name)
    code, printed = cli_json(capsys, ["simulate", path, "--json"])
    assert code == 0
    assert same_json(run_scenario(path, "simulate")) == printed
    code, with_series = cli_json(capsys, ["simulate", path, "--json", "--series"])
    assert code == 0 and set(with_series) > set(printed)
    assert same_json(run_scenario(path, "simulate", series=True)) == with_series


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW_CAMPAIGNS else n
                                  for n in CAMPAIGN_EXAMPLES])
def test_campaign_examples(capsys, name):
    path = str(EXAMPLES / name)
    code, printed = cli_json(capsys, ["campaign", path, "--json"])
    res = run_scenario(path, "campaign")
    assert code == (0 if res.complete else 3)
    assert same_json(res) == printed
    if load_scenario(path).data.get("campaign", {}).get("windows_km"):
        assert len(printed["windows"]) == len(load_scenario(path).data["campaign"]["windows_km"])


def test_campaign_mode_and_a_paused_run(capsys):
    path = str(EXAMPLES / "tumbling_cylinder.toml")
    code, printed = cli_json(capsys, ["campaign", path, "--json", "--mode", "averaged", "--max-segments", "3"])
    assert code == 3 and printed["status"] == "running"
    res = run_scenario(path, "campaign", mode="averaged", max_segments=3)
    assert not res.complete and same_json(res) == printed and "windows" not in printed
    with pytest.raises(IonShepherdError, match="--mode"):
        run_scenario(path, "campaign", mode="fast")


@pytest.mark.slow
def test_render_and_force_from_the_photo(capsys, tmp_path):
    path = str(EXAMPLES / "seed001_camera.toml")
    photo = tmp_path / "photo.png"
    code, printed = cli_json(capsys, ["render", path, "-o", str(photo), "--json"])
    assert code == 0 and printed.pop("output") == str(photo)
    assert same_json(run_scenario(path, "render")) == printed
    code, printed = cli_json(capsys, ["force", path, "--image", str(photo), "--json"])
    assert code == 0
    assert same_json(run_scenario(path, "force", image=str(photo))) == printed
    with pytest.raises(IonShepherdError, match="--contour"):
        run_scenario(path, "force", image=str(photo), contour="convex")


@pytest.mark.slow
def test_camera_is_the_photo_check_the_sweep_runs():
    # the sweep's "camera" command: render, estimate the force from the photo, compare with the truth
    path = EXAMPLES / "seed001_camera.toml"
    data = tomllib.loads(path.read_text())
    d = same_json(run_scenario(data, "camera", source=str(path), noise_seed=3))
    truth = same_json(run_scenario(data, "force", source=str(path)))
    assert d["true_force_N"] == truth["force_N"]  # the truth is the force command's, on the same target and pose
    assert d["true_contour"] == "convex" == truth["contour"]
    # docs/camera.md: the offset-corrected photo estimate is within a few 1e-4 of the truth at 1024 px
    assert d["relative_error"] < 0.05
    other = same_json(run_scenario(data, "camera", source=str(path), noise_seed=4))
    assert other["true_force_N"] == d["true_force_N"]


def test_a_dict_and_a_scenario(capsys, tmp_path):
    path = EXAMPLES / "seed001_cylinder.toml"
    data = tomllib.loads(path.read_text())
    code, printed = cli_json(capsys, ["force", str(path), "--json"])
    assert same_json(run_scenario(data, "force")) == printed
    assert same_json(run_scenario(load_scenario(path), "force")) == printed
    # a mesh file relative to the scenario: source= gives the folder and names the file in messages
    data = {**data, "target": {"shape": "mesh", "file": "nowhere.stl"}}
    with pytest.raises(ScenarioError, match=r"here\.toml: \[target\] file:.*nowhere\.stl"):
        run_scenario(data, "force", source=str(tmp_path / "here.toml"))


def test_unknown_command_and_bad_scenario():
    with pytest.raises(IonShepherdError, match=r"unknown command 'forse'; one of force, render, budget"):
        run_scenario(EXAMPLES / "seed001_cylinder.toml", "forse")
    with pytest.raises(ScenarioError, match=r"\[orbit\]: missing table"):
        run_scenario(EXAMPLES / "seed001_cylinder.toml", "simulate")
    with pytest.raises(TypeError, match="a path, a Scenario or a dict"):
        run_scenario(42, "force")


def test_results_have_short_reprs():
    path = EXAMPLES / "seed000_relative.toml"
    for command in ("simulate", "budget"):
        assert len(repr(run_scenario(path, command))) < 300
    assert len(repr(run_scenario(EXAMPLES / "seed001_cylinder.toml", "force"))) < 300
