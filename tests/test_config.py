"""Tests of flexcrane_cli.config.description: the default crane, derived values, the explicit node list."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

from flexcrane_cli.model.beam import BoomSpec, node_stations
from flexcrane_cli.config.checks import check_consistency
from flexcrane_cli.config.description import CraneConfig
from flexcrane_cli.config.messages import ConfigError
from flexcrane_cli.config.reading import BUILTIN_NAME, config_name, load_config, parse_config, read_yaml

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_YAML = ROOT / "configs" / "coles930.yaml"
BUILTIN_YAML = ROOT / "flexcrane_cli" / "data" / "coles930.yaml"


@pytest.fixture(scope="module")
def default_cfg() -> CraneConfig:
    return load_config(None)


def test_default_config_loads(default_cfg):
    assert isinstance(default_cfg, CraneConfig)
    assert default_cfg.name == "COLES Mobile 930"
    assert default_cfg.boom.length_m == 19.5
    assert default_cfg.boom.elements_per_segment == [2, 2, 8]
    assert default_cfg.boom.node_stations_m is None
    assert default_cfg.boom.rigid is False
    assert default_cfg.motion.working_range_deg == (0.0, 75.0)
    assert default_cfg.points.jack_front_m == (4.60, -1.77)


def test_file_and_builtin_copy_agree(default_cfg):
    assert DEFAULT_YAML.read_bytes() == BUILTIN_YAML.read_bytes()
    assert load_config(DEFAULT_YAML) == default_cfg
    assert load_config(str(DEFAULT_YAML)) == default_cfg


def test_default_config_is_consistent(default_cfg):
    assert check_consistency(default_cfg) == []


def test_breakpoints(default_cfg):
    assert default_cfg.breakpoints_m() == pytest.approx([0.0, 2.0, 5.823, 19.5], abs=1e-12)


def test_ramp_rule(default_cfg):
    assert default_cfg.ramp_s(30.0) == 1.5
    assert default_cfg.ramp_s(10.0) == 1.0
    assert default_cfg.ramp_s(20.0) == pytest.approx(default_cfg.motion.ramp_fraction_of_time * 20)
    assert default_cfg.ramp_s(20.0) == pytest.approx(1.0)


def test_read_yaml_and_names():
    data, source = read_yaml(None)
    assert isinstance(data, dict) and data["name"] == "COLES Mobile 930"
    assert source == f"<built-in {BUILTIN_NAME}>"
    data2, source2 = read_yaml(DEFAULT_YAML)
    assert data2 == data and source2 == str(DEFAULT_YAML)
    assert config_name(None) == BUILTIN_NAME
    assert config_name(DEFAULT_YAML) == "coles930"


def test_config_error_prefixes_source():
    err = ConfigError(["a.b: 1: must be > 2", "c: missing required key"], "x.yaml")
    assert str(err).splitlines() == ["x.yaml: a.b: 1: must be > 2", "x.yaml: c: missing required key"]
    assert err.problems == ["a.b: 1: must be > 2", "c: missing required key"]
    assert str(ConfigError(["a: b"])) == "a: b"


def test_parse_config_rejects_non_mapping():
    with pytest.raises(ConfigError) as exc:
        parse_config([1, 2], "src")
    assert exc.value.problems[0].startswith("top level:")
    assert exc.value.source == "src"


def test_json_schema_builds():
    schema = CraneConfig.model_json_schema()
    json.dumps(schema)
    assert "node_stations_m" in schema["$defs"]["Boom"]["properties"]


def test_numeric_strings_are_numbers():
    """PyYAML reads 2e11 (no dot) as text; the number must still be accepted."""
    data, _ = read_yaml(None)
    data = copy.deepcopy(data)
    data["boom"]["youngs_modulus_Pa"] = "2e11"
    cfg = parse_config(data)
    assert cfg.boom.youngs_modulus_Pa == 2e11
    assert isinstance(cfg.boom.youngs_modulus_Pa, float)


def test_integral_float_count_is_accepted():
    data, _ = read_yaml(None)
    data = copy.deepcopy(data)
    data["boom"]["elements_per_segment"] = [2.0, 2, 8]
    assert parse_config(data).boom.elements_per_segment == [2, 2, 8]


# explicit node list ------------------------------------------------------------------------
def _with_nodes(nodes):
    data, _ = read_yaml(None)
    data = copy.deepcopy(data)
    del data["boom"]["elements_per_segment"]
    data["boom"]["node_stations_m"] = nodes
    return parse_config(data)


def test_node_list_reproduces_the_default_mesh(default_cfg):
    default_nodes = node_stations(BoomSpec.from_config(default_cfg))
    cfg = _with_nodes([float(x) for x in default_nodes])
    assert cfg.boom.elements_per_segment is None
    spec = BoomSpec.from_config(cfg)
    assert spec.node_stations_m == tuple(default_nodes)
    np.testing.assert_array_equal(node_stations(spec), default_nodes)
    assert cfg.boom.mesh_nodes_m() == pytest.approx(list(default_nodes), abs=1e-12)


def test_node_list_is_used_by_the_fe_mesh():
    nodes = [0.0, 1.0, 2.0, 4.0, 5.823, 8.0, 12.0, 16.0, 19.5]
    cfg = _with_nodes(nodes)
    np.testing.assert_array_equal(node_stations(BoomSpec.from_config(cfg)), nodes)
    from flexcrane_cli.model.beam import assemble

    fe = assemble(BoomSpec.from_config(cfg))
    assert len(fe.s_nodes) == len(nodes)
    assert fe.s_nodes[fe.interface_node] == 5.823


def test_default_mesh_nodes_match_beam(default_cfg):
    ours = default_cfg.boom.mesh_nodes_m()
    theirs = node_stations(BoomSpec.from_config(default_cfg))
    assert ours == pytest.approx(list(theirs), abs=1e-12)
    assert BoomSpec.from_config(default_cfg).node_stations_m == ()


def test_model_copy_keeps_working(default_cfg):
    """conftest and other modules derive configs with model_copy(update=...)."""
    cfg = default_cfg.model_copy(
        update={"cylinder": default_cfg.cylinder.model_copy(update={"oil_density_kg_m3": 0.0})})
    assert cfg.cylinder.oil_density_kg_m3 == 0.0
    assert check_consistency(cfg) == []
    assert math.isclose(cfg.ramp_s(30.0), 1.5)


@pytest.mark.parametrize("mode", ["json", "python"])
def test_model_dump_round_trip(default_cfg, mode):
    """chart.py ships configs to worker processes as model_dump(mode='json') (string keys)."""
    assert parse_config(default_cfg.model_dump(mode=mode)) == default_cfg
    nodes_cfg = _with_nodes([0.0, 1.0, 2.0, 4.0, 5.823, 8.0, 12.0, 16.0, 19.5])
    assert parse_config(nodes_cfg.model_dump(mode=mode)) == nodes_cfg


# values that describe a particular crane: required, never a silent COLES 930 default
CRANE_SPECIFIC = [("cylinder", "oil_density_kg_m3"), ("motion", "hook_load_kN"),
                  ("boom", "modes"), ("boom", "damping_ratio"), ("motion", "ramp_fraction_of_time"),
                  ("motion", "profile"), ("bracket", "eye_side"), ("bracket", "eye_along_m"),
                  ("chart", "tolerance_kN"), ("boom", "section", "shape"),
                  ("boom", "section", "chamfer_m"), ("boom", "modes", "bending_tip_span")]


@pytest.mark.parametrize("path", CRANE_SPECIFIC, ids=".".join)
def test_crane_specific_values_are_required(path):
    data = read_yaml(None)[0]
    node = data
    for k in path[:-1]:
        node = node[k]
    del node[path[-1]]
    with pytest.raises(ConfigError) as exc:
        parse_config(data)
    assert str(exc.value).startswith(f"{'.'.join(path)}: missing required key")


def _defaulted_fields(model, prefix=""):
    """Key paths of every field that has a default (recursing into sub-models; list items as
    ``key[].field``)."""
    from pydantic import BaseModel

    def is_model(a):
        return isinstance(a, type) and issubclass(a, BaseModel)

    out = []
    for name, f in model.model_fields.items():
        key = f"{prefix}{name}"
        if not f.is_required():
            out.append(key)
        ann = f.annotation
        is_list = getattr(ann, "__origin__", None) is list
        for a in getattr(ann, "__args__", (ann,)):
            if is_model(a):
                out.extend(_defaulted_fields(a, key + ("[]." if is_list else ".")))
    return out


def test_every_default_is_documented():
    """Each remaining default holds for every crane and is documented: the model's in
    docs/model.md §9.2, others (options of a feature) by key in the README or a docs page."""
    section = (ROOT / "docs" / "model.md").read_text().split("### 9.2", 1)[1]
    pages = [(ROOT / "README.md").read_text()] + [p.read_text() for p in (ROOT / "docs").glob("*.md")]

    def documented(key):
        leaf = key.rsplit(".", 1)[-1]
        return (f"`{key}`" in section or any(f"`{key}`" in t for t in pages)
                or any(f"`{leaf}`" in t and key.split(".")[0] in t for t in pages[1:] + pages[:1]))

    missing = [k for k in _defaulted_fields(CraneConfig)
               if k not in ("solver", "validity") and not documented(k)]
    assert missing == [], f"document these defaults (docs/model.md §9.2 or a docs page): {missing}"


def test_rod_eye_must_lie_along_the_boom():
    data = read_yaml(None)[0]
    data["bracket"]["eye_along_m"] = -6.0
    with pytest.raises(ConfigError) as exc:
        parse_config(data)
    assert exc.value.problems == [
        "bracket.eye_along_m: -6: puts the rod eye D at -0.177 m along the boom; D must lie "
        "between A0 and the tip, so the value must be between -5.823 and 13.68 m"]


@pytest.mark.parametrize("key, value, problem", [
    ("max_steps", 0, "solver.max_steps: 0: must be >= 1"),
    ("max_steps", 2.5, "solver.max_steps: 2.5: expected a whole number >= 1"),
    ("max_steps", "many", "solver.max_steps: 'many': expected a whole number >= 1"),
    ("rtol", 1.0, "solver.rtol: 1: must be in (0, 1)"),  # a survivor of mutation testing (CFG1)
    ("rtol", 0.0, "solver.rtol: 0: must be in (0, 1)"),
])
def test_solver_keys_are_validated(key, value, problem):
    from flexcrane_cli.config.json_schema import crane_json_schema
    from flexcrane_cli.config.messages import ConfigError
    from flexcrane_cli.config.reading import parse_config, read_yaml

    data = read_yaml(None)[0]
    data["solver"][key] = value
    with pytest.raises(ConfigError) as exc:
        parse_config(data)
    assert exc.value.problems == [problem]
    data["solver"]["max_steps"], data["solver"]["rtol"] = 5000, 1e-4
    assert parse_config(data).solver.max_steps == 5000
    prop = crane_json_schema()["$defs"]["Solver"]["properties"]["max_steps"]
    assert prop["type"] == "integer" and prop["minimum"] == 1 and prop["default"] == 1_000_000
