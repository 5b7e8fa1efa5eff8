"""`simulate`, `modes` and `sweep` on other meshes: plotted points chosen by boom station,
columns named by node and station (docs/simulate.md, "Plotted boom points"), frequencies converging with
the mesh, a mesh-independent rigid chart."""
from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from flexcrane_cli.geometry.stations import boom_points, named_stations_m, nearest_node
from flexcrane_cli.cli import app

runner = CliRunner()
REPO = Path(__file__).resolve().parents[1]
L_M, A_M = 19.5, 5.823


def _config(tmp_path, name, **boom):
    data = yaml.safe_load((REPO / "configs/coles930.yaml").read_text())
    data["boom"].pop("elements_per_segment", None)
    data["boom"].update(boom)
    data.pop("plots", None)  # the default stations: foot_span_mid, mid, tip
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


EXPLICIT = [0.0, 1.0, 2.0, 4.0, 5.823, 8.0, 11.0, 14.0, 17.0, 19.5]


@pytest.mark.parametrize("name, boom, n_nodes", [
    ("coarse", {"elements_per_segment": [1, 1, 4]}, 7),
    ("nodes16", {"elements_per_segment": [2, 3, 10]}, 16),
    ("nodes25", {"elements_per_segment": [4, 4, 16]}, 25),
    ("explicit", {"node_stations_m": EXPLICIT}, 10),
])
def test_simulate_on_meshes(tmp_path, name, boom, n_nodes):
    out = tmp_path / "sim"
    res = runner.invoke(app, ["simulate", str(_config(tmp_path, name, **boom)), "--time", "10",
                              "--out", str(out)])
    assert res.exit_code == 0, res.output
    df = pd.read_csv(out / "history.csv")
    defl = [c for c in df.columns if re.fullmatch(r"defl_node\d+_s[\d.]+m_m", c)]
    assert len(defl) == n_nodes
    assert defl[-1] == f"defl_node{n_nodes}_s19.50m_m"
    for png in ("deflections.png", "tip_response.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"
    # the plotted points are the nodes nearest to A0-A's middle, the boom's middle and the tip
    line = next(ln for ln in res.output.splitlines() if "plotted boom points" in ln)
    shown = [(int(n), float(s)) for n, s in re.findall(r"node (\d+) \(s = ([\d.]+) m", line)]
    s_nodes = [float(re.search(r"_s([\d.]+)m_m", c).group(1)) for c in defl]
    want = [A_M / 2, L_M / 2, L_M]
    assert [n for n, _ in shown] == [nearest_node(s_nodes, s) + 1 for s in want]
    for (n, s), w in zip(shown, want):
        # no node is nearer to the station than the one shown (independent of nearest_node)
        assert abs(s - w) <= min(abs(x - w) for x in s_nodes) + 0.006
    assert shown[-1] == (n_nodes, 19.5)


def test_coles_config_plots_the_papers_nodes(tmp_path):
    """configs/coles930.yaml lists the paper's stations: nodes 3, 8 and 13 of its mesh."""
    out = tmp_path / "sim"
    res = runner.invoke(app, ["simulate", "configs/coles930.yaml", "--time", "10", "--rigid",
                              "--no-plots", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "node 3 (s = 2.00 m, G), node 8 (s = 10.95 m, 10.75), node 13 (s = 19.50 m, tip)" in res.output


def test_boom_points_names_and_duplicates():
    names = named_stations_m(L_M, A_M, [("A0", 0.0), ("G", 2.0), ("C", 19.5)])
    assert names["A"] == A_M and names["foot_span_mid"] == pytest.approx(A_M / 2)
    assert names["tip_span_mid"] == pytest.approx((A_M + L_M) / 2)
    nodes = [0.0, 2.0, 5.823, 12.0, 19.5]
    pts = boom_points(["tip", "C", 19.4, "G", 1.0], names, nodes)
    # tip, C and 19.4 m are the same node: shown once; a tie (1.0 m) takes the first node
    assert [(p.node, p.station) for p in pts] == [(5, "tip"), (2, "G"), (1, "1")]


@pytest.mark.parametrize("stations, message", [
    (["tip", "nose"], "plots.stations[1]: 'nose': unknown station"),
    ([25.0], "plots.stations[0]: 25: outside the boom"),
    ([True], "plots.stations[0]: true: expected a distance from A0 in m or a station name"),
    ([], "plots.stations: [] : must list at least 1 item"),
])
def test_bad_plot_stations(tmp_path, stations, message):
    data = yaml.safe_load((REPO / "configs/coles930.yaml").read_text())
    data["plots"] = {"stations": stations}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    res = runner.invoke(app, ["validate", str(path)])
    assert res.exit_code == 2
    assert message.replace(" : ", ": ") in res.output, res.output
    assert "Traceback" not in res.output


def test_modes_converge_with_the_mesh(tmp_path):
    """`modes` on 4, 8 and 16 tip-span elements (halving h): the FE frequencies of the tip span
    converge from above at close to the h^4 rate of cubic Hermite elements (error ratios >= 8
    per halving, reference 32 elements; measured 2nd mode 25.083, 25.062, 25.060, 25.060 Hz),
    and the loaded crane's frequencies do not depend on the mesh (1e-3 Hz)."""
    freqs, loaded = [], []
    for k, eps in enumerate(([1, 1, 4], [2, 2, 8], [4, 4, 16], [8, 8, 32])):
        out = tmp_path / f"m{k}"
        res = runner.invoke(app, ["modes", str(_config(tmp_path, f"m{k}", elements_per_segment=eps)),
                                  "--step-deg", "30", "--out", str(out)])
        assert res.exit_code == 0, res.output
        boom = pd.read_csv(out / "boom_modes.csv")
        tip = boom[boom.family == "bending_tip_span"].sort_values("mode")
        freqs.append(tip.fe_frequency_Hz.iloc[1])
        loaded.append(pd.read_csv(out / "loaded_modes.csv").f2_Hz.to_numpy())
    err = [f - freqs[-1] for f in freqs[:-1]]
    assert all(e > 0 for e in err)  # consistent mass: from above
    assert err[0] / err[1] >= 8 and err[1] / err[2] >= 8
    for f2 in loaded[:-1]:
        assert abs(f2 - loaded[-1]).max() < 1e-3


def test_rigid_sweep_does_not_depend_on_the_mesh(tmp_path):
    """The rigid chart uses the boom's mass cloud only (Gauss points exact for the linear taper):
    the same tipping loads on a 7-node and a 25-node mesh."""
    charts = []
    for name, eps in (("coarse", [1, 1, 4]), ("fine", [4, 4, 16])):
        res = runner.invoke(app, ["sweep", str(_config(tmp_path, name, elements_per_segment=eps)),
                                  "--times", "10", "--directions", "up", "--radii", "9,14", "--rigid",
                                  "--jobs", "1", "--quiet", "--out", str(tmp_path / "o")])
        assert res.exit_code == 0, res.output
        charts.append(pd.read_csv(tmp_path / "o" / name / "load_chart.csv"))
    a, b = charts
    assert len(a) == len(b) == 8  # static, full range up, start at R, envelope at 2 radii
    pd.testing.assert_series_equal(a.tipping_load_kN, b.tipping_load_kN, rtol=1e-6)
