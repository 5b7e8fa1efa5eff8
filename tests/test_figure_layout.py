"""Every figure the product writes, drawn at the narrowest and the widest table it can have:
nothing is cut off at the canvas edge, and the provenance stamp overlaps nothing.

The check is the renderer's own: after a draw, the tight bounding box of everything drawn
(``Figure.get_tightbbox``: titles, axis labels, the tick labels actually drawn, legends,
figure texts, tables) must lie inside the canvas, and every table cell's text inside its cell.
The inputs are synthetic tables of the shapes the product makes (no simulation)."""
from __future__ import annotations

from types import SimpleNamespace

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")

from matplotlib.table import Table  # noqa: E402

from flexcrane_cli.charts.chart import STEP_RULE, rated_chart, rated_configurations  # noqa: E402
from flexcrane_cli.io import figures as plots  # noqa: E402

NAME = "COLES Mobile 930 (long variant name, test)"
STAMP = dict(rigid=False, boom_theory="second_order", config_name="coles930.yaml",
             config_sha256="0123456789abcdef" * 4)
TOL_PX = 0.5


def drawn_outside(fig) -> list[str]:
    """What lies outside the canvas after a draw (empty: nothing is cut off)."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    W, H = fig.get_size_inches()
    tight = fig.get_tightbbox(r)
    out = []
    if tight.x0 < -TOL_PX / fig.dpi or tight.x1 > W + TOL_PX / fig.dpi:
        out.append(f"horizontally: drawn from {tight.x0:.2f} to {tight.x1:.2f} in, canvas {W:.2f} in")
    if tight.y0 < -TOL_PX / fig.dpi or tight.y1 > H + TOL_PX / fig.dpi:
        out.append(f"vertically: drawn from {tight.y0:.2f} to {tight.y1:.2f} in, canvas {H:.2f} in")
    for t in [fig._suptitle, *fig.texts]:
        if t is None or not t.get_text():
            continue
        bb = t.get_window_extent(r)
        if bb.x0 < -TOL_PX or bb.x1 > fig.bbox.width + TOL_PX or bb.y0 < -TOL_PX or bb.y1 > fig.bbox.height + TOL_PX:
            out.append(f"figure text {t.get_text()[:40]!r} at x {bb.x0:.0f}..{bb.x1:.0f} px, "
                       f"y {bb.y0:.0f}..{bb.y1:.0f} px of {fig.bbox.width:.0f} x {fig.bbox.height:.0f}")
    for table in fig.findobj(Table):
        for (row, c), cell in table.get_celld().items():
            cb, tb = cell.get_window_extent(r), cell.get_text().get_window_extent(r)
            if tb.width > cb.width + TOL_PX or tb.height > cb.height + TOL_PX:
                out.append(f"table cell ({row}, {c}) {cell.get_text().get_text()!r}: text "
                           f"{tb.width:.0f} x {tb.height:.0f} px in a {cb.width:.0f} x {cb.height:.0f} px cell")
    return out


def stamp_overlaps(fig) -> list[str]:
    """The stamp (gid 'stamp') must be there, say what made the figure and overlap no axes."""
    r = fig.canvas.get_renderer()
    stamps = [t for t in fig.texts if t.get_gid() == "stamp"]
    assert len(stamps) == 1, "one provenance stamp per figure"
    text = stamps[0].get_text()
    for part in ("flexible boom (second_order)", "coles930.yaml sha256 01234567", "flexcrane "):
        assert part in text.replace("\n", " "), (part, text)
    sb = stamps[0].get_window_extent(r)
    out = [f"stamp overlaps axes {ax.get_label() or k}" for k, ax in enumerate(fig.axes)
           if ax.get_visible() and ax.get_tightbbox(r) is not None and sb.overlaps(ax.get_tightbbox(r))]
    others = [t for t in [fig._suptitle, *fig.texts] if t is not None and t is not stamps[0]]
    return out + [f"stamp overlaps {type(a).__name__}" for a in [*fig.legends, *others]
                  if a.get_visible() and sb.overlaps(a.get_window_extent(r))]


def assert_fits(fig):
    problems = drawn_outside(fig) + stamp_overlaps(fig)
    assert not problems, "\n".join(problems)


# --- synthetic tables of the product's shapes --------------------------------------------

def chart_of(n_radii: int, times=(10.0,), directions=("up",), flags=True) -> pd.DataFrame:
    """A load chart (rows as charts.chart.assemble_chart makes them) with the given curves."""
    radius = np.linspace(4.0, 40.0, n_radii) if n_radii > 1 else np.array([10.0])
    static = 2000.0 / radius
    rows = [dict(curve="static", direction="", motion_time_s=np.nan, radius_m=r, theta_deg=45.0,
                 tipping_load_kN=w, validity="ok") for r, w in zip(radius, static)]
    lowest = static.copy()
    for k, T in enumerate(times):
        for j, d in enumerate(directions):
            w = static * (0.8 + 0.02 * k + 0.01 * j)
            lowest = np.minimum(lowest, w)
            rows += [dict(curve="dynamic", direction=d, motion_time_s=T, radius_m=r, theta_deg=45.0,
                          tipping_load_kN=x, bracket_kN=0.1,
                          validity="large_swing" if flags and i == n_radii - 1 else "ok")
                     for i, (r, x) in enumerate(zip(radius, w))]
    rows += [dict(curve="envelope", direction="", motion_time_s=np.nan, radius_m=r, theta_deg=45.0,
                  tipping_load_kN=w, governing_curve="dynamic 10 s up",
                  validity="large_swing" if flags and i == n_radii - 1 else "ok")
             for i, (r, w) in enumerate(zip(radius, lowest))]
    df = pd.DataFrame(rows)
    df["rated_load_kN"] = np.minimum(df.tipping_load_kN / 1.5, 98.1)
    df.loc[df.curve == "manufacturer", "rated_load_kN"] = np.nan
    return df


NARROW = dict(n_radii=1, times=(10.0,), directions=("up",))
WIDE = dict(n_radii=20, times=(60.0, 30.0, 20.0, 10.0, 5.0), directions=("up", "down"))
SHAPES = pytest.mark.parametrize("shape", [NARROW, WIDE], ids=["narrowest", "widest"])
META = dict(crane_name=NAME, rating_note="rated load = tipping load / 1.5, at most 98.1 kN "
            "(structural limit)", **STAMP)


@SHAPES
def test_rated_chart_figure_fits(shape):
    chart = chart_of(**shape)
    table = rated_chart(chart, 9.81, 98.1)
    heads = {stem: text for stem, text, _ in rated_configurations(chart)}
    if len(heads) > 3:  # the longest headings a chart of operator motions can have
        first = next(k for k in heads if k not in ("static", "all_motions"))
        heads[first] = "luffing up in 60 s: full range, start at R, stop at R, LMI stop 0.3 s"
    fig = plots.rated_chart_figure(table, dict(META, step_rule=STEP_RULE, configurations=heads,
                                               flag_notes={"large_swing": "load swing > 10°"}))
    assert_fits(fig)


@SHAPES
def test_load_chart_figure_fits(shape):
    chart = chart_of(**shape)
    fig = plots.load_chart_figure(chart, dict(META, rated_label="rated = envelope / 1.5",
                                              gravity_m_s2=9.81,
                                              flag_notes={"large_swing": "load swing > 10°"}))
    assert_fits(fig)


def history_of(n_nodes: int, duration_s: float) -> pd.DataFrame:
    t = np.linspace(0.0, duration_s, 400)
    theta = 75.0 * t / duration_s
    cols = dict(t_s=t, theta_deg=theta, radius_m=20 * np.cos(np.radians(theta)),
                piston_force_N=4e5 + 1e5 * np.cos(np.radians(theta)), F_A_N=3e4 - 600.0 * theta)
    for node in range(1, n_nodes + 1):
        s = 19.5 * (node - 1) / max(n_nodes - 1, 1)
        c = f"defl_node{node}_s{s:.2f}m_m"
        cols[c] = (node / n_nodes) ** 2 * (0.05 * np.cos(np.radians(theta)) + 0.004 * np.sin(15 * t))
        cols["quasi_static_" + c] = (node / n_nodes) ** 2 * 0.05 * np.cos(np.radians(theta))
    return pd.DataFrame(cols)


@pytest.mark.parametrize("n_nodes, duration_s", [(2, 1.0), (25, 300.0)], ids=["narrowest", "widest"])
def test_history_figures_fit(n_nodes, duration_s):
    history = history_of(n_nodes, duration_s)
    meta = dict(STAMP, crane_name=NAME, load_kN=100.0, motion_time_s=duration_s,
                direction="down (lmi_stop, R = 12.5 m)")
    nodes = list(range(1, n_nodes + 1))
    modes = pd.DataFrame(dict(theta_deg=[0.0, 75.0], f1_Hz=[0.3, 0.35], f2_Hz=[1.3, 3.7]))
    for name, fig in plots.history_figures(history, meta, nodes=nodes, modes=modes).items():
        try:
            assert_fits(fig)
        except AssertionError as exc:
            raise AssertionError(f"{name}: {exc}") from None


def family_members(n: int):
    cfg = SimpleNamespace(gravity_m_s2=9.81, chart=SimpleNamespace(structural_limit_kN=98.1))
    out = []
    for k in range(n):
        label = f"counterweight_N-{15000 * k}_outriggers-{'extended' if k % 2 else 'retracted'}"
        out.append((label, {"chassis.counterweight_N": 15000.0 * k, "outriggers": "extended"},
                    chart_of(14 if n > 1 else 1), cfg))
    return out


@pytest.mark.parametrize("n_members", [1, 12], ids=["narrowest", "widest"])
def test_family_figure_fits(n_members):
    from flexcrane_cli.io.family_summary import family_figure, family_summary

    members = family_members(n_members)
    _, table = family_summary(members)
    assert_fits(family_figure("coles930-variants", table, members, dict(STAMP)))


def sector_chart_of(sectors, n_radii):
    radius = np.linspace(4.0, 17.0, n_radii) if n_radii > 1 else np.array([10.0])
    rows = []
    for k, (name, lo, hi) in enumerate(sectors):
        w = 2000.0 / radius * (1 - 0.1 * k)
        rows += [dict(sector=name, slew_from_deg=lo, slew_to_deg=hi, curve="envelope",
                      radius_m=r, tipping_load_kN=x, rated_load_kN=min(x / 1.5, 98.1))
                 for r, x in zip(radius, w)]
    return pd.DataFrame(rows)


SECTORS = [("front", -36.5, 36.5), ("left", 36.5, 143.1), ("rear", 143.1, 216.9),
           ("right", 216.9, 323.5), ("360", 0.0, 360.0), ("90", 90.0, 90.0), ("30:60", 30.0, 60.0)]


@pytest.mark.parametrize("sectors, n_radii", [(SECTORS[:1], 1), (SECTORS, 40)],
                         ids=["narrowest", "widest"])
def test_sector_chart_figure_fits(sectors, n_radii):
    from flexcrane_cli.io.sector_figures import sector_chart_figure

    fig = sector_chart_figure(sector_chart_of(sectors, n_radii), dict(META, gravity_m_s2=9.81))
    assert_fits(fig)


def safe_luffing_of(n_radii, loads):
    rows = []
    for d in ("up", "down"):
        for load in loads:
            for i, r in enumerate(np.linspace(4, 17, n_radii) if n_radii > 1 else [10.0]):
                T = [4.0, 12.0, np.inf][i % 3]
                rows.append(dict(motion="full", direction=d, load_case=load, radius_m=r,
                                 load_kN=40.0, shortest_time_s=T, non_monotone=i % 5 == 4,
                                 validity="large_swing" if i % 4 == 1 else "ok", status="ok"))
    return pd.DataFrame(rows)


@pytest.mark.parametrize("n_radii, loads", [(1, ["rated"]), (40, ["rated", "40 kN", "60 kN", "80 kN"])],
                         ids=["narrowest", "widest"])
def test_safe_luffing_figure_fits(n_radii, loads):
    from flexcrane_cli.io.operator_figures import safe_luffing_figure

    meta = dict(STAMP, crane_name=NAME, margin_kN=0.0, ramp_s=1.0, shortest_time_s=4.0,
                longest_time_s=300.0)
    assert_fits(safe_luffing_figure(safe_luffing_of(n_radii, loads), meta))


def lmi_of(n_radii, motions):
    rows = []
    for i, r in enumerate(np.linspace(4, 17, n_radii) if n_radii > 1 else [10.0]):
        for case in ("rest, rated load", "rest, tipping load"):
            rows.append(dict(case=case, motion="rest", theta_deg=70 - 3 * i, radius_m=r,
                             pressure_bar=200.0, pressure_min_bar=200.0, pressure_max_bar=200.0))
        for m in motions:
            rows.append(dict(case=f"{m}, rated load", motion="full", theta_deg=70 - 3 * i,
                             radius_m=r, pressure_bar=210.0, pressure_min_bar=150.0,
                             pressure_max_bar=260.0))
    return pd.DataFrame(rows)


@pytest.mark.parametrize("n_radii, motions", [(1, ["10 s up"]),
                                              (20, ["30 s up", "30 s down", "10 s up", "10 s down",
                                                    "5 s up", "5 s down"])],
                         ids=["narrowest", "widest"])
def test_lmi_figure_fits(n_radii, motions):
    from flexcrane_cli.io.operator_figures import lmi_figure

    meta = dict(STAMP, crane_name=NAME, bore_mm=200.0)
    assert_fits(lmi_figure(lmi_of(n_radii, motions), meta))


@pytest.mark.parametrize("duration_s", [2.0, 600.0], ids=["short", "long"])
def test_slew_history_figure_fits(duration_s):
    from flexcrane_cli.io.slew_figures import EDGES, slew_history_figure

    t = np.linspace(0.0, duration_s, 400)
    history = pd.DataFrame(dict(t_s=t, psi_deg=90 * t / duration_s, psi_rate_deg_s=90 / duration_s,
                                swing_radial_deg=10 * np.sin(t), swing_tangential_deg=np.cos(t),
                                **{f"margin_{e}_Nm": 4e5 * (1 + k) + 1e5 * np.sin(t)
                                   for k, e in enumerate(EDGES)}))
    meta = dict(STAMP, crane_name=NAME, slew_from_deg=-180.0, slew_to_deg=180.0,
                slew_time_s=duration_s, radius_m=11.96, theta_deg=45.0, load_kN=30.0)
    assert_fits(slew_history_figure(history, meta))


@pytest.mark.parametrize("n_radii, times", [(1, [10.0]), (30, [60.0, 30.0, 20.0, 10.0, 5.0])],
                         ids=["narrowest", "widest"])
def test_slew_chart_figure_fits(n_radii, times):
    from flexcrane_cli.io.slew_figures import slew_chart_figure

    radius = np.linspace(4.0, 17.0, n_radii) if n_radii > 1 else np.array([10.0])
    rows = [dict(curve=c, radius_m=r, tipping_load_kN=f * 600 / r, rated_load_kN=f * 400 / r)
            for c, f in (("static_slew_range", 1.0), ("static_360", 0.9)) for r in radius]
    rows += [dict(curve="dynamic", radius_m=r, slew_time_s=T, boom="flexible",
                  tipping_load_kN=0.8 * 600 / r, rated_load_kN=0.8 * 400 / r,
                  ratio_to_static=0.8, validity="large_swing" if i == 0 else "ok")
             for T in times for i, r in enumerate(radius)]
    df = pd.DataFrame(rows).assign(slew_from_deg=0.0, slew_to_deg=90.0)
    assert_fits(slew_chart_figure(df, NAME, META["rating_note"], STAMP))


@pytest.mark.parametrize("n_radii", [1, 30], ids=["narrowest", "widest"])
def test_lift_off_figures_fit(n_radii):
    from flexcrane_cli.io.lift_off_figures import lift_off_chart_figure, lift_off_history_figure

    t = np.linspace(0.0, 1.2, 300)
    history = pd.DataFrame(dict(t_s=t, rope_force_N=3e4 * (1 + np.sin(20 * t)),
                                F_A_N=8e4 + 4e4 * np.sin(20 * t)))
    phi2 = dict(HC1=1.14, HC2=1.27, HC3=1.4, HC4=1.54)
    meta = dict(STAMP, crane_name=NAME, load_kN=30.0, radius_m=10.0, hook_speed_m_s=0.5,
                phi=1.86, lift_time_s=0.1, en_phi2=phi2, rated_label="rated = lifting off / 1.5")
    assert_fits(lift_off_history_figure(history, meta))
    radius = np.linspace(4.0, 17.0, n_radii) if n_radii > 1 else np.array([10.0])
    chart = pd.DataFrame(dict(radius_m=radius, static_tipping_load_kN=600 / radius,
                              static_sagged_tipping_load_kN=560 / radius,
                              lift_off_tipping_load_kN=300 / radius, rated_load_kN=200 / radius))
    phi = pd.DataFrame([dict(radius_m=r, load_kN=f * 400 / r, phi=1.5 + f, phi_series=1.9,
                             **{f"phi2_{k}": v for k, v in phi2.items()})
                        for r in radius for f in (0.25, 0.5, 1.0)])
    assert_fits(lift_off_chart_figure(chart, phi, meta))


def test_family_table_with_long_member_names_fits():
    """family_rated_t.png of the COLES 930 variants: member names without spaces
    (counterweight_N-0_outriggers-extended) are broken after their _ and - so that each
    heading stays inside its column (a static chart per member, rigid boom)."""
    from pathlib import Path

    from flexcrane_cli.charts.chart import assemble_chart
    from flexcrane_cli.charts.plan import BuiltCrane
    from flexcrane_cli.config.family import load_any
    from flexcrane_cli.io.family_summary import family_summary, family_table_figure

    family = Path(__file__).resolve().parents[1] / "configs" / "coles930_family.yaml"
    members = [(name.split("/", 1)[1], {"variant": name}, assemble_chart(BuiltCrane.build(cfg, rigid=True), []),
                cfg)
               for name, cfg in load_any(family)]
    assert max(len(m[0]) for m in members) > 30
    _, table = family_summary(members)
    assert_fits(family_table_figure("coles930-variants", table, members, dict(STAMP)))
