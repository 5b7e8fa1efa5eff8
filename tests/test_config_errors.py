"""Every wrong input: one clear line per problem (key path, value, what is allowed), exit code 2,
no traceback, no output files. Each case mutates the default YAML mapping, writes it to a
temporary file and runs ``crane-chart validate`` (a few cases ``simulate --out DIR``)."""

from __future__ import annotations

import copy
import re
from importlib import resources
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from flexcrane_cli.cli import app
from flexcrane_cli.config.messages import ConfigError
from flexcrane_cli.config.reading import load_config, read_yaml

DELETE = object()
runner = CliRunner()


class Rename:
    def __init__(self, new: str):
        self.new = new


def mutated(mutations) -> dict:
    data = copy.deepcopy(read_yaml(None)[0])
    for path, value in mutations:
        node = data
        for key in path[:-1]:
            node = node[key]
        last = path[-1]
        if value is DELETE:
            del node[last]
        elif isinstance(value, Rename):
            node[value.new] = node.pop(last)
        else:
            node[last] = value
    return data


def write(tmp_path: Path, data, name="crane.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def error_lines(result) -> list[str]:
    return [line for line in result.stderr.splitlines() if line.strip()]


def assert_clean_failure(result, expected: list[str], n_lines: int | None = 1):
    out = result.output + result.stderr
    assert result.exit_code == 2, out
    assert "Traceback" not in out
    assert result.exception is None or isinstance(result.exception, SystemExit)
    lines = error_lines(result)
    assert lines, "no error message"
    for line in lines:
        assert line.startswith("error: "), line
        assert "Input should" not in line and "pydantic" not in line.lower(), line
    if n_lines is not None:
        assert len(lines) == n_lines, lines
    text = "\n".join(lines)
    for piece in expected:
        assert piece in text, f"{piece!r} not in:\n{text}"


B = "boom"
NODES_NO_A = [0.0, 1.0, 2.0, 4.0, 8.0, 19.5]
# (id, mutations, expected pieces of the message; n_lines)
CASES = [
    # missing and unknown keys
    ("missing-key", [((B, "length_m"), DELETE)],
     ["boom.length_m: missing required key; expected a number (m)"], 1),
    ("missing-section", [(("chart",), DELETE)], ["chart: missing required key"], 1),
    ("missing-station-key", [((B, "stations", 1, "width_m"), DELETE)],
     ["boom.stations[1].width_m: missing required key"], 1),
    ("unknown-key-typo", [((B, "youngs_modulus_Pa"), Rename("youngs_modulus_pa"))],
     ["boom.youngs_modulus_pa: unknown key; did you mean 'youngs_modulus_Pa'?"], 1),
    ("unknown-key-typo-top", [(("chart",), Rename("chrat"))],
     ["chrat: unknown key; did you mean 'chart'?"], 1),
    ("unknown-key-no-match", [((B, "colour"), "red")],
     ["boom.colour: unknown key; allowed keys here: length_m"], 1),
    # wrong types
    ("string-for-number", [((B, "youngs_modulus_Pa"), "abc")],
     ["boom.youngs_modulus_Pa: 'abc': expected a number (Pa)"], 1),
    ("list-for-number", [(("chassis", "weight_N"), [1, 2])],
     ["chassis.weight_N: [1, 2]: expected a number (N)"], 1),
    ("bool-for-number", [((B, "length_m"), True)], ["boom.length_m: true: expected a number (m)"], 1),
    ("null-for-number", [(("rope", "initial_length_m"), None)],
     ["rope.initial_length_m: null: expected a number (m)"], 1),
    ("number-for-mapping", [((B, "section"), 5)],
     ["boom.section: 5: expected a mapping with the keys shape, wall_thickness_m, chamfer_m"], 1),
    ("number-for-list", [(("chart", "radii_m"), 5)],
     ["chart.radii_m: 5: expected a list of numbers (m)"], 1),
    ("number-for-text", [(("name",), 12)], ["name: 12: expected text"], 1),
    ("station-null", [((B, "stations", 1), None)],
     ["boom.stations[1]: null: expected a mapping with the keys name, s_m"], 1),
    ("decimal-comma", [((B, "length_m"), "19,5")],
     ["boom.length_m: '19,5': expected a number (m); use a decimal point: 19.5"], 1),
    ("point-not-a-pair", [(("points", "jack_front_m"), [4.6])],
     ["points.jack_front_m: [4.6]: expected a pair [x, y] of numbers (m)"], 1),
    ("point-coordinate-string", [(("points", "jack_front_m"), [4.6, "low"])],
     ["points.jack_front_m[1]: 'low': expected a number (m)"], 1),
    ("choice", [((B, "section", "shape"), "boxx")],
     ["boom.section.shape: 'boxx': must be one of 'octagonal_box', 'box'; did you mean 'box'?"], 1),
    ("choice-in-list", [(("motion", "directions"), ["up", "dwn"])],
     ["motion.directions[1]: 'dwn': must be one of 'up', 'down'; did you mean 'down'?"], 1),
    ("non-integer-count", [((B, "elements_per_segment"), [2, 2.5, 8])],
     ["boom.elements_per_segment[1]: 2.5: expected a whole number >= 1"], 1),
    ("count-range", [((B, "gauss_points"), 20)], ["boom.gauss_points: 20: must be in [2, 10]"], 1),
    ("dict-key-type", [(("motion", "ramp_s_by_time"), {"fast": 1.0, 30.0: 1.5})],
     ["motion.ramp_s_by_time[fast]: key 'fast': expected a number (s)"], 1),
    # units written into the value
    ("unit-GPa", [((B, "youngs_modulus_Pa"), "200 GPa")],
     ["boom.youngs_modulus_Pa: '200 GPa': expected a plain number in Pa", "write 2e+11"], 1),
    ("unit-mm", [((B, "stations", 1, "width_m"), "560 mm")],
     ["boom.stations[1].width_m: '560 mm': expected a plain number in m", "write 0.56"], 1),
    ("unit-same", [(("motion", "hook_load_kN"), "32.4 kN")],
     ["motion.hook_load_kN: '32.4 kN': expected a plain number in kN", "write 32.4"], 1),
    ("unit-unknown", [(("chassis", "weight_N"), "20 t")],
     ["chassis.weight_N: '20 t': expected a plain number in N"], 1),
    ("unit-percent", [((B, "damping_ratio"), "2 %")],
     ["boom.damping_ratio: '2 %': expected a plain number without a unit: write 0.02"], 1),
    # non-positive lengths, masses, moduli
    ("negative-width", [((B, "stations", 2, "width_m"), -0.3)],
     ["boom.stations[2].width_m: -0.3: must be > 0 (m)"], 1),
    ("zero-length", [((B, "length_m"), 0)], ["boom.length_m: 0: must be > 0 (m)"], 1),
    ("zero-weight", [(("chassis", "weight_N"), 0.0)], ["chassis.weight_N: 0: must be > 0 (N)"], 1),
    ("negative-density", [(("piston", "density_kg_m3"), -7850.0)],
     ["piston.density_kg_m3: -7850: must be > 0 (kg/m3)"], 1),
    ("zero-modulus", [((B, "youngs_modulus_Pa"), 0)],
     ["boom.youngs_modulus_Pa: 0: must be > 0 (Pa)"], 1),
    ("negative-station", [((B, "stations", 0, "s_m"), -1.0)],
     ["boom.stations[0].s_m: -1: must be >= 0 (m)"], 1),
    # sections
    ("wall-too-thick", [((B, "section", "wall_thickness_m"), 0.3)],
     ["boom.section.wall_thickness_m: 0.3: too large for the section at boom.stations[2] "
      "(0.4 x 0.3 m); must be less than half the smaller side, 0.15 m"], 1),
    ("chamfer-too-large", [((B, "section", "chamfer_m"), 0.2)],
     ["boom.section.chamfer_m: 0.2: too large for the section at boom.stations[2]"], 1),
    ("piston-wall", [(("piston", "wall_thickness_m"), 0.1)],
     ["piston.wall_thickness_m: 0.1: must be less than half the outer diameter"], 1),
    ("cylinder-diameters", [(("cylinder", "inner_diameter_m"), 0.25)],
     ["cylinder.inner_diameter_m: 0.25: must be less than cylinder.outer_diameter_m = 0.246"], 1),
    ("piston-in-cylinder", [(("piston", "outer_diameter_m"), 0.24)],
     ["piston.outer_diameter_m: 0.24: must be less than cylinder.inner_diameter_m = 0.23"], 1),
    # stations
    ("stations-out-of-order", [((B, "stations", 1, "s_m"), 0.0)],
     ["boom.stations[1].s_m: 0: must be larger than the previous station's "
      "boom.stations[0].s_m = 0"], 1),
    ("station-outside-boom", [((B, "stations", 1, "s_m"), 25.0)],
     ["boom.stations[1].s_m: 25: outside the boom; stations lie within [0, boom.length_m = 19.5]"],
     1),
    ("last-station-not-tip", [((B, "stations", 2, "s_m"), 19.0)],
     ["boom.stations[2].s_m: 19: must equal boom.length_m = 19.5"], 1),
    ("first-station-not-A0", [((B, "stations", 0, "s_m"), 0.5)],
     ["boom.stations[0].s_m: 0.5: must be 0"], 1),
    ("too-few-stations", [((B, "stations"), [{"s_m": 0.0, "height_m": 0.5, "width_m": 0.4}])],
     ["boom.stations: [{'s_m': 0, 'height_m': 0.5, 'width_m': 0.4}]: must list at least 2 items"],
     1),
    ("bracket-outside-boom", [((B, "bracket_station_m"), 20.0)],
     ["boom.bracket_station_m: 20: must lie inside the boom, between 0 and boom.length_m = 19.5"],
     1),
    # mesh
    ("element-counts", [((B, "elements_per_segment"), [2, 2])],
     ["boom.elements_per_segment: [2, 2]: must list 3 counts, one per segment between the "
      "breakpoints [0, 2, 5.823, 19.5]"], 1),
    ("mesh-missing", [((B, "elements_per_segment"), DELETE)],
     ["boom.elements_per_segment: missing required key", "boom.node_stations_m"], 1),
    ("nodes-and-counts", [((B, "node_stations_m"), [0.0, 2.0, 5.823, 19.5])],
     ["boom.node_stations_m: [0, 2, 5.823, 19.5]: give either boom.elements_per_segment or "
      "boom.node_stations_m, not both"], 1),
    ("nodes-without-A", [((B, "elements_per_segment"), DELETE), ((B, "node_stations_m"), NODES_NO_A)],
     ["boom.node_stations_m: [0, 1, 2, 4, 8, 19.5]: no node at the bracket station A, "
      "boom.bracket_station_m = 5.823"], 1),
    ("nodes-without-station", [((B, "elements_per_segment"), DELETE),
                               ((B, "node_stations_m"), [0.0, 1.0, 5.823, 19.5])],
     ["boom.node_stations_m: [0, 1, 5.823, 19.5]: no node at boom.stations[1].s_m = 2 (G)"], 1),
    ("nodes-not-increasing", [((B, "elements_per_segment"), DELETE),
                              ((B, "node_stations_m"), [0.0, 2.0, 1.0, 5.823, 19.5])],
     ["boom.node_stations_m[2]: 1: must be larger than the previous node 2"], 1),
    ("nodes-no-tip", [((B, "elements_per_segment"), DELETE),
                      ((B, "node_stations_m"), [0.0, 2.0, 5.823, 19.0])],
     ["boom.node_stations_m[3]: 19: must equal boom.length_m = 19.5 (the last node is the tip C)"],
     1),
    ("nodes-no-zero", [((B, "elements_per_segment"), DELETE),
                       ((B, "node_stations_m"), [0.5, 2.0, 5.823, 19.5])],
     ["boom.node_stations_m[0]: 0.5: must be 0"], 1),
    ("nodes-nan", [((B, "elements_per_segment"), DELETE),
                   ((B, "node_stations_m"), [0.0, 2.0, float("nan"), 19.5])],
     ["boom.node_stations_m[2]: .nan: expected a finite number (m)"], 1),
    # modes and damping
    ("zero-modes", [((B, "modes"), {"axial": 0, "bending_foot_span": 0, "bending_tip_span": 0})],
     ["boom.modes: 0 modes in all", "boom.rigid: true"], 1),
    ("negative-modes", [((B, "modes", "axial"), -1)], ["boom.modes.axial: -1: must be >= 0"], 1),
    ("too-many-modes", [((B, "modes", "bending_tip_span"), 40)],
     ["boom.modes.bending_tip_span: 40: must be <= 16"], 1),
    ("damping-one", [((B, "damping_ratio"), 1.0)], ["boom.damping_ratio: 1: must be in [0, 1)"], 1),
    ("damping-negative", [((B, "damping_ratio"), -0.1)],
     ["boom.damping_ratio: -0.1: must be in [0, 1)"], 1),
    # booleans, NaN, infinity
    ("bool-number", [((B, "rigid"), 3)], ["boom.rigid: 3: expected true or false"], 1),
    ("bool-string", [((B, "rigid"), "maybe")], ["boom.rigid: 'maybe': expected true or false"], 1),
    ("nan", [((B, "length_m"), float("nan"))],
     ["boom.length_m: .nan: expected a finite number (m), not NaN or infinity"], 1),
    ("inf", [(("motion", "hook_load_kN"), float("inf"))],
     ["motion.hook_load_kN: .inf: expected a finite number (kN)"], 1),
    ("minus-inf", [(("points", "chassis_cg_x_m"), float("-inf"))],
     ["points.chassis_cg_x_m: -.inf: expected a finite number (m)"], 1),
    ("nan-string", [(("cylinder", "length_m"), "nan")],
     ["cylinder.length_m: 'nan': expected a finite number (m)"], 1),
    # working range and the cylinder stroke
    ("stroke-past-cylinder", [(("piston", "length_m"), 1.0)],
     ["motion.working_range_deg: 75: puts the piston head 5.29 m from B0, past the cylinder "
      "length cylinder.length_m = 3.44 m"], 1),
    ("stroke-behind-B0", [(("piston", "length_m"), 5.0)],
     ["motion.working_range_deg: 0: puts the piston head 1.519 m behind B0"], 1),
    ("range-order", [(("motion", "working_range_deg"), [75.0, 0.0])],
     ["motion.working_range_deg: [75, 0]: must be [low, high] with -90 < low < high < 90 (deg)"], 1),
    ("range-short", [(("motion", "working_range_deg"), [0.0])],
     ["motion.working_range_deg: [0]: expected a pair [low, high] of numbers (deg)"], 1),
    ("range-dead-point", [(("motion", "working_range_deg"), [-40.0, 75.0])],
     ["motion.working_range_deg: [-40, 75]: the lift cylinder passes its dead point at -13.37 deg"],
     1),
    # chart radii
    ("radius-outside-range", [(("chart", "radii_m"), [2.0, 4.0])],
     ["chart.radii_m[0]: 2: outside the radii of the working range motion.working_range_deg, "
      "[3.217, 17.67] m"], 1),
    ("radius-inside-tipping-edge", [(("points", "jack_front_m"), [6.0, -1.77])],
     ["chart.radii_m[0]: 4: puts the tip inside the tipping edge; must be more than 4.17 m"], 1),
    # jacks
    ("jacks-order", [(("points", "jack_rear_m"), [5.0, -1.77])],
     ["points.jack_rear_m: x = 5: must be behind (less than) the front jack, points.jack_front_m "
      "x = 4.6"], 1),
    ("chassis-cg-outside-jacks", [(("points", "chassis_cg_x_m"), 5.0)],
     ["points.chassis_cg_x_m: 5: must lie between the jacks"], 1),
    # motion
    ("time-shorter-than-ramps", [(("motion", "ramp_s_by_time"), {30.0: 1.5, 10.0: 6.0})],
     ["motion.times_s[1]: 10: shorter than its two ramps of 6 s (motion.ramp_s_by_time[10]); the "
      "motion time must be longer than 12 s"], 1),
    ("ramp-table-entry", [(("motion", "ramp_s_by_time"), {30.0: 1.5, 10.0: 1.0, 4.0: 3.0})],
     ["motion.ramp_s_by_time[4]: 3: two ramps of 3 s do not fit in the motion time 4 s"], 1),
    ("zero-motion-time", [(("motion", "times_s"), [30.0, 0.0])],
     ["motion.times_s[1]: 0: must be > 0 (s)"], 1),
    ("ramp-fraction", [(("motion", "ramp_fraction_of_time"), 0.5)],
     ["motion.ramp_fraction_of_time: 0.5: must be in (0, 0.5)"], 1),
    ("hook-load-negative", [(("motion", "hook_load_kN"), -3.0)],
     ["motion.hook_load_kN: -3: must be > 0 (kN)"], 1),
    ("hook-load-zero", [(("motion", "hook_load_kN"), 0)], ["motion.hook_load_kN: 0: must be > 0 (kN)"],
     1),
    # several problems: one line each
    ("several", [((B, "length_m"), -1.0), (("motion", "hook_load_kN"), "heavy"),
                 (("chart", "tolerance_kN"), 0.0)],
     ["boom.length_m: -1: must be > 0 (m)", "motion.hook_load_kN: 'heavy': expected a number (kN)",
      "chart.tolerance_kN: 0: must be > 0 (kN)"], 3),
]


@pytest.mark.parametrize("mutations, expected, n_lines",
                         [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_validate_reports_one_line_per_problem(tmp_path, mutations, expected, n_lines):
    path = write(tmp_path, mutated(mutations))
    result = runner.invoke(app, ["validate", str(path)])
    assert_clean_failure(result, expected, n_lines)
    # every line names the file and then the key path
    for line in error_lines(result):
        assert line.startswith(f"error: {path}: "), line


def test_the_same_problems_through_the_api(tmp_path):
    """load_config raises ConfigError with the same lines (source prefix, no pydantic dump)."""
    path = write(tmp_path, mutated([((B, "youngs_modulus_Pa"), "200 GPa")]))
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    assert exc.value.source == str(path)
    assert exc.value.problems == [
        "boom.youngs_modulus_Pa: '200 GPa': expected a plain number in Pa (the unit is part of "
        "the key's name): write 2e+11"]


def test_valid_config_passes(tmp_path):
    path = write(tmp_path, mutated([]))
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 0, result.output
    assert "ok (COLES Mobile 930)" in result.stdout
    assert result.stderr == ""


def test_valid_node_list_passes(tmp_path):
    nodes = [0.0, 1.0, 2.0, 4.0, 5.823, 8.0, 12.0, 16.0, 19.5]
    path = write(tmp_path, mutated([((B, "elements_per_segment"), DELETE),
                                    ((B, "node_stations_m"), nodes)]))
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 0, result.output
    assert load_config(path).boom.node_stations_m == nodes


def test_one_bad_file_among_good_ones(tmp_path):
    good = write(tmp_path, mutated([]), "good.yaml")
    bad = write(tmp_path, mutated([((B, "rigid"), 3)]), "bad.yaml")
    result = runner.invoke(app, ["validate", str(good), str(bad)])
    assert result.exit_code == 2
    assert f"{good}: ok" in result.stdout
    assert error_lines(result) == [f"error: {bad}: boom.rigid: 3: expected true or false"]


# YAML-level problems -----------------------------------------------------------------------
DEFAULT_TEXT = resources.files("flexcrane_cli.data").joinpath("coles930.yaml").read_text()
LENGTH_LINE = "  length_m: 19.5"
LENGTH_LINENO = DEFAULT_TEXT.splitlines().index(next(
    line for line in DEFAULT_TEXT.splitlines() if line.startswith(LENGTH_LINE))) + 1

TEXT_CASES = [
    ("syntax-flow", DEFAULT_TEXT.replace(LENGTH_LINE, "  length_m: [19.5", 1),
     [f"YAML syntax error at line {LENGTH_LINENO + 1}, column 3"]),
    ("syntax-indent", DEFAULT_TEXT.replace(LENGTH_LINE, " " + LENGTH_LINE, 1),
     ["YAML syntax error at line", "check the indentation"]),
    ("tab", DEFAULT_TEXT.replace(LENGTH_LINE, "\tlength_m: 19.5", 1),
     [f"YAML syntax error at line {LENGTH_LINENO}, column 1: a tab character; indent with spaces"]),
    ("duplicate-key", DEFAULT_TEXT.replace(LENGTH_LINE, LENGTH_LINE + "\n  length_m: 20.0", 1),
     [f"boom.length_m: duplicate key at line {LENGTH_LINENO + 1} (first given at line "
      f"{LENGTH_LINENO})"]),
    ("yaml-nan", DEFAULT_TEXT.replace(LENGTH_LINE, "  length_m: .nan", 1),
     ["boom.length_m: .nan: expected a finite number (m)"]),
    ("yaml-inf", DEFAULT_TEXT.replace("hook_load_kN: 32.4", "hook_load_kN: .inf", 1),
     ["motion.hook_load_kN: .inf: expected a finite number (kN)"]),
    ("yaml-bool-word", DEFAULT_TEXT.replace("rigid: false", "rigid: 3", 1),
     ["boom.rigid: 3: expected true or false"]),
    ("control-character", "name: a\x00b\n",
     ["YAML syntax error at line 1, column 8: character #x0000 is not allowed in YAML"]),
    ("undefined-alias", DEFAULT_TEXT.replace(LENGTH_LINE, "  length_m: *len", 1),
     [f"YAML syntax error at line {LENGTH_LINENO}, column 13: found undefined alias 'len'"]),
    ("empty", "# nothing here\n", ["top level: the file is empty"]),
    ("not-a-mapping", "- 1\n- 2\n", ["top level: [1, 2]: not a mapping"]),
    ("two-documents", DEFAULT_TEXT + "---\nname: other\n",
     ["YAML syntax error at line", "expected a single document"]),
]


@pytest.mark.parametrize("text, expected", [c[1:] for c in TEXT_CASES], ids=[c[0] for c in TEXT_CASES])
def test_yaml_problems(tmp_path, text, expected):
    path = tmp_path / "crane.yaml"
    path.write_text(text)
    result = runner.invoke(app, ["validate", str(path)])
    assert_clean_failure(result, expected, 1)


def test_unreadable_files(tmp_path):
    missing = tmp_path / "nope.yaml"
    result = runner.invoke(app, ["validate", str(missing)])
    assert_clean_failure(result, [f"{missing}: cannot read the config file"], 1)
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"name: \xff\xfe\n")
    result = runner.invoke(app, ["validate", str(binary)])
    assert_clean_failure(result, ["cannot read the config file: not UTF-8 text"], 1)
    result = runner.invoke(app, ["validate", str(tmp_path)])
    assert_clean_failure(result, ["cannot read the config file"], 1)


def test_numbers_without_a_dot_are_numbers(tmp_path):
    """PyYAML reads 2e11 as text; it must be accepted as the number it means."""
    path = tmp_path / "crane.yaml"
    path.write_text(DEFAULT_TEXT.replace("youngs_modulus_Pa: 2.0e11", "youngs_modulus_Pa: 2e11"))
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 0, result.output
    assert load_config(path).boom.youngs_modulus_Pa == 2e11


# simulate: the same messages, and nothing is written ----------------------------------------
SIM_CASES = [
    ("unknown-key", [((B, "youngs_modulus_Pa"), Rename("youngs_modulus_pa"))],
     ["boom.youngs_modulus_pa: unknown key; did you mean 'youngs_modulus_Pa'?"]),
    ("nan", [((B, "stations", 1, "height_m"), float("nan"))],
     ["boom.stations[1].height_m: .nan: expected a finite number (m)"]),
    ("stroke", [(("piston", "length_m"), 1.0)],
     ["motion.working_range_deg: 75: puts the piston head 5.29 m from B0"]),
]


@pytest.mark.parametrize("mutations, expected", [c[1:] for c in SIM_CASES],
                         ids=[c[0] for c in SIM_CASES])
def test_simulate_writes_nothing_on_bad_input(tmp_path, mutations, expected):
    path = write(tmp_path, mutated(mutations))
    out = tmp_path / "out"
    result = runner.invoke(app, ["simulate", str(path), "--out", str(out), "--no-plots"])
    assert_clean_failure(result, expected, 1)
    assert not out.exists() or not any(out.rglob("*"))


def test_simulate_writes_nothing_on_bad_input_existing_dir(tmp_path):
    path = write(tmp_path, mutated([((B, "section", "wall_thickness_m"), 0.3)]))
    out = tmp_path / "out"
    out.mkdir()
    result = runner.invoke(app, ["simulate", str(path), "--out", str(out)])
    assert_clean_failure(result, ["boom.section.wall_thickness_m: 0.3: too large"], 1)
    assert list(out.iterdir()) == []


def test_messages_have_the_documented_shape():
    """Each line: key path, then the value, then what is allowed (spot check of the format)."""
    pat = re.compile(r"^[A-Za-z_]\w*(?:\.\w+|\[[^\]]+\])*: ")
    for _, mutations, _, _ in CASES:
        with pytest.raises(ConfigError) as exc:
            from flexcrane_cli.config.reading import parse_config

            parse_config(mutated(mutations))
        for line in exc.value.problems:
            assert pat.match(line), line
            assert "\n" not in line


def test_libyaml_and_the_python_parser_read_the_same_documents(monkeypatch):
    """config.reading parses with libyaml when PyYAML has it and re-parses any failure with the
    pure-Python parser (docs/speed.md, start-up): every shipped config gives the same document
    both ways, and a tab after "key:" (libyaml accepts it, PyYAML does not) stays refused."""
    from flexcrane_cli.config import reading

    if getattr(yaml, "CSafeLoader", None) is None:
        pytest.skip("PyYAML without libyaml")
    root = Path(__file__).resolve().parents[1] / "configs"
    for path in sorted(root.glob("*.yaml")):
        text = path.read_text()
        assert reading._load_yaml_text(text, str(path)) == reading._load_yaml_text_python(text, str(path))
    with pytest.raises(ConfigError, match="tab character"):
        reading._load_yaml_text("a:\t1\n", "x.yaml")
    # the pure-Python parser words the failures: libyaml is not asked for them
    monkeypatch.setattr(yaml, "CSafeLoader", None)
    assert reading._load_yaml_text("a: 1\n", "x.yaml") == {"a": 1}
