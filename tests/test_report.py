"""The HTML report (docs/report.md): parses, holds every chart row and every figure, no
external resource; the report command's bad input."""
from __future__ import annotations

import base64
import json
import subprocess
from html.parser import HTMLParser

import numpy as np
import pandas as pd
import pytest


class _Collect(HTMLParser):
    """Tables (by id) as lists of rows of cell texts, images, and every URL-like attribute."""

    def __init__(self):
        super().__init__()
        self.tables, self.images, self.urls, self.tags = {}, [], [], []
        self._table = self._row = self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        for k in ("href", "src", "action", "data"):
            if k in a:
                self.urls.append(a[k])
        if tag == "table":
            self._table = self.tables.setdefault(a.get("id", f"t{len(self.tables)}"), [])
        elif tag == "tr" and self._table is not None:
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = ""
        elif tag == "img":
            self.images.append(a)

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append(self._cell.strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self._table.append(self._row)
            self._row = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data


@pytest.fixture(scope="module")
def chart_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    r = subprocess.run(["crane-chart", "sweep", "--radii", "8,12,16", "--times", "10", "--directions", "up", "--rigid",
                        "--jobs", "1", "--lmi", "--safe-luffing", "--report", "--quiet",
                        "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out / "coles930"


@pytest.fixture(scope="module")
def operator_dir(tmp_path_factory):
    """An operator-motion chart: a run of its own, in a folder of its own (a chart folder holds
    the files of one run only, docs/robustness.md)."""
    out = tmp_path_factory.mktemp("report_op")
    r = subprocess.run(["crane-chart", "sweep", "--radii", "8,12,16", "--times", "10", "--rigid",
                        "--jobs", "1", "--motion", "to_radius", "--report", "--quiet",
                        "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out / "coles930"


def parse(path):
    p = _Collect()
    p.feed(path.read_text())
    p.close()
    return p


def test_operator_motion_report(operator_dir):
    """The report of an operator-motion chart: its own table, its figures, nothing else."""
    p = parse(operator_dir / "report.html")
    op = pd.read_csv(operator_dir / "load_chart_to_radius.csv")
    op_header, op_rows = p.tables["tipping-loads-to_radius"][0], p.tables["tipping-loads-to_radius"][1:]
    assert p.tables["rated-chart-to_radius"][0] == list(
        pd.read_csv(operator_dir / "rated_chart_to_radius.csv", comment="#").columns)
    op_env = op[op.curve == "envelope"].sort_values("radius_m")
    assert [float(r[0]) for r in op_rows] == list(op_env.radius_m)
    op_published = pd.read_csv(operator_dir / "rated_chart_to_radius.csv", comment="#")
    assert [float(r[op_header.index("rated_kN")]) for r in op_rows] == list(op_published.envelope_kN)
    assert "rated-chart" not in p.tables
    assert sorted(i["alt"] for i in p.images) == ["load_chart_to_radius.png",
                                                  "range_diagram_to_radius.png",
                                                  "rated_chart_to_radius.png"]


def prov_of(p):
    return dict(tuple(r) for r in p.tables["provenance"][1:])


def test_report_content(chart_dir):
    text = (chart_dir / "report.html").read_text()
    p = _Collect()
    p.feed(text)
    p.close()
    chart = pd.read_csv(chart_dir / "load_chart.csv")
    env = chart[chart.curve == "envelope"].sort_values("radius_m")
    # the "Rated load chart" section is the rated chart (manufacturers' form), cell for cell
    rated_csv = pd.read_csv(chart_dir / "rated_chart.csv", comment="#")
    rated = p.tables["rated-chart"]
    assert rated[0] == list(rated_csv.columns)
    for row, (_, want) in zip(rated[1:], rated_csv.iterrows()):
        for cell, value in zip(row, want):
            if isinstance(value, float) and not np.isfinite(value):
                assert cell == ""
            elif isinstance(value, float):
                assert float(cell) == pytest.approx(value, rel=1e-3)
            else:
                assert cell == str(value)
    assert "step rule" in text.split('id="rated-chart"')[0].rsplit("<h2>", 1)[1]
    tipping = p.tables["tipping-loads"]
    header, rows = tipping[0], tipping[1:]
    assert len(rows) == len(env) == 3
    published = rated_csv.set_index("radius_m")
    names = {"full": "full range", "from_radius": "start at R", "to_radius": "stop at R",
             "lmi_stop": "LMI stop 0.3 s"}
    for row, (_, e) in zip(rows, env.iterrows()):
        cells = dict(zip(header, row))
        assert float(cells["radius_m"]) == e.radius_m
        # the one rated load: the published rated chart's (step rule, rounded down)
        assert float(cells["rated_kN"]) == published.envelope_kN[e.radius_m]
        assert float(cells["envelope_kN"]) == pytest.approx(e.tipping_load_kN, rel=1e-3)
        assert cells["governing"] == e.governing_curve
        for _, d in chart[(chart.curve == "dynamic") & (chart.radius_m == e.radius_m)].iterrows():
            name = f"{d.motion_time_s:g} s {d.direction}, {names[d.motion]} (kN)"
            assert float(cells[name]) == pytest.approx(d.tipping_load_kN, rel=1e-3)
    assert prov_of(p)["envelope = lowest of"] == (
        "static; luffing up in 10 s: full range, start at R")
    # every figure of the folder, embedded and decodable
    pngs = sorted(f.name for f in chart_dir.glob("*.png"))
    assert pngs == ["lmi_table.png", "load_chart.png", "range_diagram.png", "rated_chart.png",
                    "safe_luffing_time.png"]
    assert sorted(i["alt"] for i in p.images) == pngs
    for img in p.images:
        assert img["src"].startswith("data:image/png;base64,")
        raw = base64.b64decode(img["src"].split(",", 1)[1])
        assert raw == (chart_dir / img["alt"]).read_bytes()
    # nothing external: every URL is inline data
    assert all(u.startswith("data:") for u in p.urls)
    assert "link" not in p.tags and "script" not in p.tags and "iframe" not in p.tags
    assert "http://" not in text and "https://" not in text
    # provenance, checks, tables of the extras, assumptions
    prov = dict(tuple(r) for r in p.tables["provenance"][1:])
    man = json.loads((chart_dir / "manifest.json").read_text())
    assert prov["config sha256"] == man["config_sha256"]
    assert prov["chart created (UTC)"] == json.loads((chart_dir / "run_log.json").read_text())["created_utc"]
    assert "created_utc" not in man  # the tracked manifest stays reproducible
    checks = p.tables["checks"][1:]
    assert len(checks) >= 4 and all(c[1] == "passed" for c in checks), checks
    assert len(p.tables["safe-luffing-time"]) - 1 == len(pd.read_csv(chart_dir / "safe_luffing_time.csv"))
    assert len(p.tables["lmi-table"]) - 1 == len(pd.read_csv(chart_dir / "lmi_table.csv"))
    assert "chassis:" in text and "assumed" in text  # the crane description and its assumptions


def test_report_command(chart_dir, tmp_path):
    """`crane-chart report DIR` on the parent folder rewrites the report; a folder without a
    chart is bad input (exit 2, one line)."""
    (chart_dir / "report.html").unlink()
    r = subprocess.run(["crane-chart", "report", str(chart_dir.parent), "--no-checks"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (chart_dir / "report.html").is_file()
    bad = subprocess.run(["crane-chart", "report", str(tmp_path)], capture_output=True, text=True)
    assert bad.returncode == 2
    assert len(bad.stderr.strip().splitlines()) == 1 and "FOLDER" in bad.stderr
