"""Chart families: expansion, errors naming member and key, the family summary."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from flexcrane_cli.cli import app
from flexcrane_cli.config.family import load_family, set_key
from flexcrane_cli.model.crane import build_model
from flexcrane_cli.charts.tipping import static_tipping_load_N

REPO = Path(__file__).resolve().parents[1]
FAMILY = REPO / "configs" / "coles930_family.yaml"
runner = CliRunner()
SMALL = ["--rigid", "--times", "10", "--directions", "up", "--radii", "6,14", "--quiet"]


def test_example_family_expands_to_six_validated_members():
    name, members = load_family(FAMILY)
    assert name == "coles930-variants" and len(members) == 6
    labels = [m.label for m in members]
    assert "counterweight_N-15000_outriggers-retracted" in labels
    m = members[labels.index("counterweight_N-15000_outriggers-retracted")]
    assert m.cfg.chassis.counterweight_N == 15000.0 and m.cfg.points.jack_front_m == (4.1, -1.77)
    assert m.cfg.footprint.jack_front_left_m == (4.1, 1.5)
    assert m.values == {"chassis.counterweight_N": 15000.0, "outriggers": "retracted"}
    assert "counterweight_N=15000, outriggers=retracted" in m.cfg.name


def test_counterweight_raises_static_tipping_load_by_its_moment():
    """Closed form: a counterweight ΔW at x_cw adds ΔW (x_B − x_cw) / (x_tip − x_B) to the
    static tipping load (moment balance about the front jack)."""
    _, members = load_family(FAMILY)
    by = {m.label: m.cfg for m in members}
    base, heavy = by["counterweight_N-0_outriggers-extended"], by["counterweight_N-30000_outriggers-extended"]
    theta = np.radians([20.0, 50.0])
    w0 = static_tipping_load_N(build_model(base, rigid=True), theta)
    w1 = static_tipping_load_N(build_model(heavy, rigid=True), theta)
    xB, xcw = heavy.points.jack_front_m[0], heavy.chassis.counterweight_x_m
    x_tip = heavy.points.boom_foot_A0_m[0] + heavy.boom.length_m * np.cos(theta)
    np.testing.assert_allclose(w1 - w0, 30000.0 * (xB - xcw) / (x_tip - xB), rtol=1e-9)


def _family(tmp_path, **changes):
    data = yaml.safe_load(FAMILY.read_text())
    data.update(changes)
    p = tmp_path / "fam.yaml"
    p.write_text(yaml.safe_dump(data))
    (tmp_path / "coles930.yaml").write_text((REPO / "configs" / "coles930.yaml").read_text())
    return p


@pytest.mark.parametrize("changes, texts", [
    (dict(variations={"chassis.counterweight_N": [0.0, -5.0]}),
     ["member counterweight_N--5", "chassis.counterweight_N"]),
    (dict(variations={"boom.stations[7].height_m": [0.5]}), ["boom.stations[7].height_m", "does not exist"]),
    (dict(variations={"chassis.counterwieght_N": [1.0]}), ["member", "counterwieght_N"]),
    (dict(variations={"chassis.counterweight_N": 5.0}), ["variations.chassis.counterweight_N"]),
    (dict(base="missing.yaml"), ["base", "missing.yaml"]),
])
def test_family_errors_name_member_and_key(tmp_path, changes, texts):
    res = runner.invoke(app, ["validate", str(_family(tmp_path, **changes))])
    assert res.exit_code == 2 and "Traceback" not in res.output, res.output
    for t in texts:
        assert t in res.output


def test_set_key_paths():
    d = {"a": {"b": [1, {"c": 2}]}}
    set_key(d, "a.b[1].c", 5)
    set_key(d, "x.y", 1)
    assert d == {"a": {"b": [1, {"c": 5}]}, "x": {"y": 1}}
    with pytest.raises(ValueError):
        set_key(d, "a..b", 1)


def test_family_sweep_writes_members_and_summary(tmp_path):
    res = runner.invoke(app, ["sweep", str(FAMILY), *SMALL, "--jobs", "1", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    fam = tmp_path / "coles930-variants"
    _, members = load_family(FAMILY)
    long = pd.read_csv(fam / "family_chart.csv")
    table = pd.read_csv(fam / "family_rated_t.csv").set_index("radius_m")
    assert list(table.columns) == [m.label for m in members]
    for m in members:
        chart = pd.read_csv(fam / m.label / "load_chart.csv")
        env = chart[chart.curve == "envelope"].set_index("radius_m")
        # the member's rated chart as printed (step rule, rounded down), value for value
        rated = pd.read_csv(fam / m.label / "rated_chart.csv", comment="#").set_index("radius_m")
        np.testing.assert_array_equal(table[m.label].to_numpy(), rated.envelope_t.to_numpy())
        assert np.all(table[m.label] <= env.rated_load_kN / 9.81 + 1e-12)
        mine = long[long.member == m.label]
        assert len(mine) == len(chart) and set(mine.outriggers) == {m.values["outriggers"]}
    # more counterweight never lowers a tipping load; retracted outriggers never raise one
    env = long[long.curve == "envelope"].pivot(index="radius_m", columns="member", values="tipping_load_kN")
    for o in ("extended", "retracted"):
        cols = [f"counterweight_N-{w}_outriggers-{o}" for w in (0, 15000, 30000)]
        assert np.all(np.diff(env[cols].to_numpy(), axis=1) > 0)
    assert np.all(env["counterweight_N-0_outriggers-retracted"] < env["counterweight_N-0_outriggers-extended"])
    assert (fam / "family_comparison.png").read_bytes()[:4] == b"\x89PNG"


def test_failed_member_blocks_summary(tmp_path):
    """A member whose chart fails: reported by name, the others written, no summary."""
    p = _family(tmp_path, variations={"chassis.counterweight_N": [0.0]},
                options={"boom": {"ok": {"boom.damping_ratio": 0.02},
                                  "bad": {"motion.ramp_s_by_time": {10.0: 0.1}}}})  # tips unloaded
    res = runner.invoke(app, ["sweep", str(p), *SMALL, "--jobs", "1", "--out", str(tmp_path / "o")])
    assert res.exit_code == 1, res.output
    assert "boom-bad" in res.output and "Traceback" not in res.output
    assert (tmp_path / "o" / "coles930-variants" / "counterweight_N-0_boom-ok" / "load_chart.csv").exists()
    assert not (tmp_path / "o" / "coles930-variants" / "family_chart.csv").exists()
