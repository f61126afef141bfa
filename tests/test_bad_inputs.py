"""A table-driven corpus of bad inputs (issue 12): every one ends with exit 2, one line on stderr
naming the file, the table and the key, no traceback, no warning, and nothing left behind.

Each case is ``(id, command, example, edits, expected)``: an example scenario of the package with
``edits`` (``{"table.key": value}``, :data:`DELETE` removes a key) is written to ``tmp_path``, the
command runs on it in-process (``ionshepherd.cli.main``) with an output destination inside
``tmp_path``, and the one line must contain ``expected`` (the table and key) and the file's name.
The size cases run with ``IONSHEPHERD_MEMORY_LIMIT=4G`` so that they do not depend on the machine.
Cases marked "issue 12" reproduce the issue's lists "Memory without limits" and "Messages that name
the wrong key" (before the fix: an out-of-memory kill, a traceback, or the wrong key named).
"""

from __future__ import annotations

import json
import tomllib
import warnings
from pathlib import Path

import pytest

import ionshepherd
from ionshepherd.cli import main

EXAMPLES = Path(ionshepherd.__file__).parent / "examples"
DELETE = object()

#: Command -> (example file, extra argv builder: the output destination inside the folder).
COMMANDS = {
    "force": ("seed001_cylinder.toml", lambda d: ["--plot", str(d / "force.png")]),
    "render": ("seed001_camera.toml", lambda d: ["-o", str(d / "photo.png")]),
    "budget": ("seed000_compensator.toml", lambda d: ["--plot", str(d / "plots")]),
    "simulate": ("seed000_relative.toml", lambda d: ["--plot", str(d / "plots")]),
    "campaign": ("seed000_campaign.toml", lambda d: ["--checkpoint", str(d / "state.npz")]),
    "campaign-target": ("tumbling_cylinder.toml", lambda d: ["--checkpoint", str(d / "state.npz")]),
    "sweep": ("sweeps/compensator_trade.toml", lambda d: ["--out", str(d / "store"), "--no-progress"]),
}


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def dump_toml(data: dict) -> str:
    """A small TOML writer for the examples: tables of scalars and lists, arrays of tables."""
    lines = []
    for name, table in data.items():
        if isinstance(table, list):  # [[parameter]]
            for item in table:
                lines.append(f"[[{name}]]")
                lines += [f"{k} = {_toml_value(v)}" for k, v in item.items()]
            continue
        lines.append(f"[{name}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def _edit(data: dict, edits: dict) -> dict:
    for dotted, value in edits.items():
        table, _, key = dotted.partition(".")
        if table.startswith("parameter["):
            tab = data["parameter"][int(table[len("parameter["):-1])]
        elif table == "parameter+":  # append a [[parameter]]
            data["parameter"].append(value)
            continue
        else:
            tab = data.setdefault(table, {})
        if value is DELETE:
            tab.pop(key, None)
        else:
            tab[key] = value
    return data


def _write_case(tmp_path: Path, command: str, edits: dict) -> tuple[list[str], Path]:
    example, extra = COMMANDS[command]
    data = tomllib.loads((EXAMPLES / example).read_text())
    name = "scenario.toml"
    if command == "sweep":
        data["sweep"]["scenario"] = str(EXAMPLES / "seed000_compensator.toml")
        name = "sweep.toml"
    path = tmp_path / name
    path.write_text(dump_toml(_edit(data, edits)))
    cli = "campaign" if command == "campaign-target" else command
    return [cli, str(path), *extra(tmp_path)], path


# (id, command, edits, expected text in the line)
CASES = [
    # --- force: values --------------------------------------------------------------------------
    ("beam-density-negative", "force", {"beam.density_m3": -1.0}, "[beam] density_m3"),
    ("beam-radius-string", "force", {"beam.radius_m": "a"}, "[beam] radius_m"),
    ("beam-divergence-95", "force", {"beam.divergence_deg": 95.0}, "[beam] divergence_deg"),
    ("beam-unknown-key", "force", {"beam.densty_m3": 1.0}, "[beam] densty_m3"),
    ("target-length-zero", "force", {"target.length_m": 0.0}, "[target] length_m"),
    ("target-shape-cube", "force", {"target.shape": "cube"}, "[target] shape"),
    ("target-typo-key", "force", {"target.lenght_m": 2.0}, "[target] lenght_m"),
    # issue 12: a diameter of 1e200 was reported as length_m (with overflow warnings)
    ("target-diameter-1e200", "force", {"target.diameter_m": 1e200}, "[target] diameter_m"),
    ("target-length-1e200", "force", {"target.length_m": 1e200}, "[target] length_m"),
    ("frustum-end-1e200", "force", {"target.shape": "frustum", "target.diameter_m": DELETE, "target.length_m": 2.0,
                                    "target.diameter_start_m": 1.0, "target.diameter_end_m": 1e200,
                                    "target.segments": 64}, "[target] diameter_end_m"),
    ("box-size-1e300", "force", {"target.shape": "box", "target.diameter_m": DELETE, "target.length_m": DELETE,
                                 "target.segments": DELETE, "target.size_m": [1.0, 1.0, 1e300]}, "[target] size_m"),
    ("pose-position-2", "force", {"pose.position_m": [0.0, 0.0]}, "[pose] position_m"),
    ("pose-krylov-string", "force", {"pose.krylov_deg": "x"}, "[pose] krylov_deg"),
    ("force-method-magic", "force", {"force.method": "magic"}, "[force] method"),
    ("table-typo", "force", {"beem.density_m3": 1.0}, "[beem]"),
    # --- force: sizes (issue 12: 1e30 segments end in a traceback, 1e8 run for minutes) -----------
    ("segments-1e30", "force", {"target.segments": 1e30}, "[target] segments"),
    ("segments-1e8", "force", {"target.segments": 100_000_000}, "[target] segments"),
    ("segments-surface", "force", {"target.segments": 20_000, "force.method": "surface"}, "[target] segments"),
    ("grid-rings-sectors", "force", {"force.rings": 100_000, "force.sectors": 100_000}, "[force] rings"),
    ("grid-sectors", "force", {"force.sectors": 10_000_000}, "[force] sectors"),
    ("sphere-subdivisions-8", "force", {"target.shape": "sphere", "target.length_m": DELETE, "target.segments": DELETE,
                                        "target.subdivisions": 8}, "[target] subdivisions"),
    # --- force: meshes --------------------------------------------------------------------------
    ("mesh-missing", "force", {"target.shape": "mesh", "target.length_m": DELETE, "target.diameter_m": DELETE,
                               "target.segments": DELETE, "target.file": "nowhere.stl"}, "[target] file"),
    ("mesh-suffix", "force", {"target.shape": "mesh", "target.length_m": DELETE, "target.diameter_m": DELETE,
                              "target.segments": DELETE, "target.file": "garbage.txt"}, "[target] file"),
    # issue 12: a garbage mesh was reported as "No module named 'charset_normalizer'"
    ("mesh-garbage-stl", "force", {"target.shape": "mesh", "target.length_m": DELETE, "target.diameter_m": DELETE,
                                   "target.segments": DELETE, "target.file": "garbage.stl"}, "[target] file"),
    ("mesh-garbage-ply", "force", {"target.shape": "mesh", "target.length_m": DELETE, "target.diameter_m": DELETE,
                                   "target.segments": DELETE, "target.file": "garbage.ply"}, "[target] file"),
    ("mesh-garbage-obj", "force", {"target.shape": "mesh", "target.length_m": DELETE, "target.diameter_m": DELETE,
                                   "target.segments": DELETE, "target.file": "garbage.obj"}, "[target] file"),
    # --- render ----------------------------------------------------------------------------------
    # issue 12: a 200,000-pixel camera ended in a traceback
    ("camera-200000-px", "render", {"camera.pixels": [200_000, 200_000]}, "[camera] pixels"),
    ("camera-10000-px", "render", {"camera.pixels": [10_000, 10_000]}, "[camera] pixels"),
    ("render-supersample-32", "render", {"camera.pixels": [4000, 4000], "render.supersample": 32}, "[render] supersample"),
    ("render-supersample-0", "render", {"render.supersample": 0}, "[render] supersample"),
    ("camera-pixels-1", "render", {"camera.pixels": [1]}, "[camera] pixels"),
    ("camera-focal-zero", "render", {"camera.focal_length_m": 0.0}, "[camera] focal_length_m"),
    ("render-bit-depth-12", "render", {"render.bit_depth": 12}, "[render] bit_depth"),
    ("render-segments-1e8", "render", {"target.segments": 100_000_000}, "[target] segments"),
    # --- budget ----------------------------------------------------------------------------------
    # issue 12: 1e-6 km steps or a 1e9 km start drove the process to 15 GB
    ("budget-step-1e-6", "budget", {"orbit.altitude_step_km": 1e-6}, "[orbit] altitude_step_km"),
    ("budget-start-1e9", "budget", {"orbit.start_altitude_km": 1e9}, "[orbit] start_altitude_km"),
    # issue 12: 3e6 altitude nodes raised MemoryError (10 m steps over 30,000 km)
    ("budget-3e6-nodes", "budget", {"orbit.start_altitude_km": 30340.0, "orbit.altitude_step_km": 0.01},
     "[orbit] altitude_step_km"),
    # issue 12: a zero main thrust was reported as compensation_max_thrust_N, which the file does not set
    ("budget-thrust-zero", "budget", {"shepherd.main_thrust_N": 0.0}, "[shepherd] main_thrust_N"),
    ("budget-max-thrust-low", "budget", {"shepherd.compensation_max_thrust_N": 1e-9},
     "[shepherd] compensation_max_thrust_N"),
    ("budget-end-above-start", "budget", {"orbit.end_altitude_km": 700.0}, "[orbit] start_altitude_km"),
    ("budget-rate-negative", "budget", {"orbit.descent_rate_km_per_day": -3.0}, "[orbit] descent_rate_km_per_day"),
    ("budget-msis-no-f107", "budget", {"atmosphere.model": "msis"}, "[atmosphere] f107"),
    ("budget-area-negative", "budget", {"compensator.area_m2": -1.0}, "[compensator] area_m2"),
    ("budget-table-typo", "budget", {"compensater.area_m2": 1.0}, "[compensater]"),
    # --- simulate --------------------------------------------------------------------------------
    # issue 12: altitude_km = 50 was reported as eccentricity
    ("sim-altitude-50", "simulate", {"simulation.altitude_km": 50.0}, "[simulation] altitude_km"),
    ("sim-eccentric-perigee", "simulate", {"simulation.eccentricity": 0.1}, "[simulation] eccentricity"),
    ("sim-eccentricity-1.5", "simulate", {"simulation.eccentricity": 1.5}, "[simulation] eccentricity"),
    ("sim-duration-1e5", "simulate", {"simulation.duration_periods": 1e5}, "[simulation] duration_periods"),
    ("sim-samples-per-period", "simulate", {"simulation.duration_periods": 1000.0, "simulation.samples_per_period": 100_000},
     "[simulation] samples_per_period"),
    ("sim-hold-1e-9", "simulate", {"simulation.update_interval_s": 1e-9}, "[simulation] update_interval_s"),
    ("sim-controller-pid", "simulate", {"simulation.controller": "pid"}, "[simulation] controller"),
    ("sim-thrust-zero", "simulate", {"shepherd.main_thrust_N": 0.0}, "[shepherd] main_thrust_N"),
    ("sim-step-1e-6", "simulate", {"orbit.altitude_step_km": 1e-6}, "[orbit] altitude_step_km"),
    # --- campaign --------------------------------------------------------------------------------
    # issue 12: [shepherd] main_thrust_N = 0 was reported as [campaign] main_thrust_N
    ("campaign-thrust-zero", "campaign", {"shepherd.main_thrust_N": 0.0}, "[shepherd] main_thrust_N"),
    ("campaign-segment-1e-9", "campaign", {"campaign.segment_days": 1e-9}, "[campaign] segment_days"),
    ("campaign-duration-1e12", "campaign", {"campaign.max_duration_days": 1e12}, "[campaign] max_duration_days"),
    ("campaign-sample-1e-6", "campaign", {"campaign.sample_s": 1e-6}, "[campaign] sample_s"),
    ("campaign-start-90", "campaign", {"orbit.start_altitude_km": 90.0, "orbit.end_altitude_km": 80.0,
                                       "campaign.windows_km": DELETE}, "[orbit] start_altitude_km"),
    ("campaign-eccentricity", "campaign", {"campaign.eccentricity": 0.5}, "[campaign] eccentricity"),
    ("campaign-mode-fast", "campaign", {"campaign.mode": "fast"}, "[campaign] mode"),
    ("campaign-step-1e-6", "campaign", {"orbit.altitude_step_km": 1e-6}, "[orbit] altitude_step_km"),
    ("campaign-table-step", "campaign-target", {"campaign.force_table_step_deg": 0.01}, "[campaign] force_table_step_deg"),
    ("campaign-table-distances", "campaign-target", {"campaign.force_table_distances_m": [10.0] * 200_000},
     "[campaign] force_table_distances_m"),
    ("campaign-target-1e200", "campaign-target", {"target.diameter_m": 1e200}, "[target] diameter_m"),
    ("campaign-target-segments", "campaign-target", {"target.segments": 1e30}, "[target] segments"),
    # --- sweep (issue 12: a 1e9-case sweep passed the 2^40 check and ran out of memory) -----------
    ("sweep-linspace-1e9", "sweep", {"parameter[0].linspace": [0.0, 150.0, 1e9]}, "[parameter[0]] linspace"),
    ("sweep-product-1e9", "sweep", {"parameter[0].linspace": [0.0, 150.0, 100_000], "parameter[1].values": DELETE,
                                    "parameter[1].linspace": [0.02, 0.05, 10_000]}, "[parameter[0]] linspace"),
    ("sweep-arange-1e9", "sweep", {"parameter[0].linspace": DELETE, "parameter[0].arange": [0.0, 150.0, 1.5e-7]},
     "[parameter[0]] arange"),
    ("sweep-samples-1e9", "sweep", {"sweep.samples": 1_000_000_000, "sweep.seed": 1,
                                    "parameter+": {"key": "debris.mass_kg", "distribution": "normal",
                                                   "mean": 1575.0, "std": 10.0}}, "[sweep] samples"),
    ("sweep-command-magic", "sweep", {"sweep.command": "magic"}, "[sweep] command"),
    ("sweep-key-typo", "sweep", {"parameter[0].key": "compensator.aera_m2"}, "[parameter[0]] key"),
    ("sweep-outputs-empty", "sweep", {"sweep.outputs": []}, "[sweep] outputs"),
]


def _garbage(tmp_path: Path) -> None:
    """Files that look like meshes and are not (fixed bytes: the test must not depend on chance)."""
    (tmp_path / "garbage.stl").write_bytes(bytes(range(256)) * 12)
    (tmp_path / "garbage.ply").write_bytes(b"\xff\xfe\x00 not a ply at all" * 50)
    (tmp_path / "garbage.obj").write_bytes("v 1 2\nf a b c\nxyz \u00e9\n".encode("latin-1") * 10)
    (tmp_path / "garbage.txt").write_text("solid nothing\n")


def test_corpus_size():
    """Issue 12 asks for a corpus over every command; this brief for at least 50 cases."""
    assert len(CASES) >= 50
    assert len({c[0] for c in CASES}) == len(CASES)
    assert {c[1] for c in CASES} >= {"force", "render", "budget", "simulate", "campaign", "sweep"}


@pytest.mark.parametrize("case_id, command, edits, expected", CASES, ids=[c[0] for c in CASES])
def test_bad_input(case_id, command, edits, expected, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("IONSHEPHERD_MEMORY_LIMIT", "4G")  # the size cases must not depend on the machine
    _garbage(tmp_path)
    argv, path = _write_case(tmp_path, command, edits)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rc = main(argv)
    out, err = capsys.readouterr()
    assert rc == 2, (rc, err)
    line = err.strip()
    assert line and "\n" not in line, err  # exactly one line
    assert "Traceback" not in line
    assert path.name in line, line  # the file
    assert expected in line, line  # the table and the key
    after = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    assert after == before  # nothing created (no photo, plot, checkpoint or store)
    # no overflow or invalid-value warning on the way to the error (a sign the check came too late)
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)], [str(w.message) for w in caught]


def test_size_refusal_names_estimate_limit_and_fix(tmp_path, capsys, monkeypatch):
    """The size line gives the count, the estimate, the limit and the fix (the smallest step that fits)."""
    monkeypatch.setenv("IONSHEPHERD_MEMORY_LIMIT", "6G")
    argv, _ = _write_case(tmp_path, "budget", {"orbit.altitude_step_km": 1e-6})
    assert main(argv) == 2
    line = capsys.readouterr().err.strip()
    assert "300,000,002 altitude nodes need ~450 GB" in line and "limit 6 GB" in line
    assert "altitude_step_km >=" in line and "IONSHEPHERD_MEMORY_LIMIT" in line


def test_limit_from_environment_refuses_the_example(tmp_path, capsys, monkeypatch):
    """A small IONSHEPHERD_MEMORY_LIMIT refuses the unchanged example (the limit is really read)."""
    monkeypatch.setenv("IONSHEPHERD_MEMORY_LIMIT", "1M")
    argv, _ = _write_case(tmp_path, "force", {})
    assert main(argv) == 2
    line = capsys.readouterr().err.strip()
    assert "[force] rings" in line and "limit 1 MB" in line  # [force] is read first


def test_bad_limit_variable_is_one_line(tmp_path, capsys, monkeypatch):
    """A limit that is not a size is an error naming the variable (exit 2, no traceback)."""
    monkeypatch.setenv("IONSHEPHERD_MEMORY_LIMIT", "lots")
    argv, _ = _write_case(tmp_path, "force", {})
    assert main(argv) == 2
    line = capsys.readouterr().err.strip()
    assert "\n" not in line and "IONSHEPHERD_MEMORY_LIMIT" in line and "'lots'" in line


def test_strings_and_booleans_in_number_lists_are_refused(tmp_path):
    """TOML lets a list hold "7" or true; numpy would read them as 7.0 and 1.0 (krylov_deg = [0, true, 45]
    gave the force of [0, 1, 45] deg).  Each is refused with the table, the key and what to write."""
    from ionshepherd.cli import main as cli

    src = (EXAMPLES / "seed001_cylinder.toml").read_text()
    for bad in ("[0, true, 45]", '[0, "45", 45]'):
        p = tmp_path / "bad.toml"
        p.write_text(src.replace("krylov_deg = [0.0, 45.0, 45.0]", f"krylov_deg = {bad}"))
        assert f"krylov_deg = {bad}" in p.read_text()
        assert cli(["force", str(p)]) == 2


def test_plot_never_replaces_a_file_that_is_not_a_png(tmp_path, capsys):
    """--plot with --overwrite may replace an earlier plot, never the scenario itself or another file."""
    from ionshepherd.cli import main as cli

    scen = tmp_path / "case.toml"
    scen.write_text((EXAMPLES / "seed001_cylinder.toml").read_text())
    before = scen.read_bytes()
    assert cli(["force", str(scen), "--plot", str(scen), "--overwrite"]) == 2
    assert scen.read_bytes() == before
    other = tmp_path / "notes.png"
    other.write_text("my notes")
    assert cli(["force", str(scen), "--plot", str(other), "--overwrite"]) == 2
    assert other.read_text() == "my notes"
    assert "is not a PNG image" in capsys.readouterr().err
    png = tmp_path / "f.png"
    assert cli(["force", str(scen), "--plot", str(png)]) == 0
    assert cli(["force", str(scen), "--plot", str(png), "--overwrite"]) == 0  # an earlier plot may be replaced


@pytest.mark.parametrize("line,new,key", [
    ("sample_s = 20.0", "sample_s = 1e-6", "sample_s"),                   # 1e9 samples: TB of memory
    ("table_step_deg = 5.0", "table_step_deg = 0.001", "table_step_deg"),   # 6e10 table nodes
    ("update_interval_s = 10.0", "update_interval_s = 1e-9", "update_interval_s"),  # 1e12 integration segments
])
def test_detumbling_sizes_are_refused_before_the_run(tmp_path, capsys, line, new, key):
    """A detumbling input that would take terabytes or years is refused in one line naming the key,
    before any table or sample is made (each ran or allocated without end before)."""
    src = (EXAMPLES / "detumbling.toml").read_text()
    assert line in src
    p = tmp_path / "d.toml"
    p.write_text(src.replace(line, new))
    assert main(["simulate", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"[detumbling] {key}" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv,flag", [
    (["simulate", "seed000_relative.toml", "--series"], "--series"),                    # without --json: ignored before
    (["campaign", "seed000_campaign.toml", "--checkpoint-every", "5"], "--checkpoint-every"),  # without --checkpoint
])
def test_a_flag_that_would_be_ignored_is_refused(capsys, argv, flag):
    """A flag that does nothing without another is an error naming both, not silently dropped."""
    argv = [argv[0], str(EXAMPLES / argv[1]), *argv[2:]]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"error: {flag}" in err


def test_a_campaign_attitude_without_a_target_is_refused(tmp_path, capsys):
    """Without [target] the beam force is a constant efficiency: an initial tumble there would be ignored,
    so it is refused naming the key (it used to run as if it were not there)."""
    src = (EXAMPLES / "seed000_campaign.toml").read_text()
    assert "[target]" not in src and "\n[campaign]\n" in src
    p = tmp_path / "c.toml"
    p.write_text(src.replace("\n[campaign]\n", "\n[campaign]\ninitial_rate_deg_s = [0, 1, 0]\n", 1))
    assert main(["campaign", str(p)]) == 2
    assert "[campaign] initial_rate_deg_s: is used only with a [target] table" in capsys.readouterr().err


def test_a_budget_that_overflows_is_one_error_line(tmp_path, capsys):
    """A debris of 1e-305 kg (a typo for 1e3?) overflowed the impulses to inf, printed with exit 0 and numpy
    warnings; it is now the one line naming the tables to check (exit 2)."""
    src = (EXAMPLES / "seed000_compensator.toml").read_text()
    assert "\nmass_kg = 1575.0" in src
    p = tmp_path / "b.toml"
    p.write_text(src.replace("\nmass_kg = 1575.0", "\nmass_kg = 1e-305", 1))
    assert main(["budget", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "is not finite" in err and "[debris]" in err
