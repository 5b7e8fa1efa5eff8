"""The runs of ``crane-chart simulate`` beyond the luffing motion, and the summaries it prints:
one slew with the load swinging (docs/slewing_motion.md), one lift-off (docs/load_cases.md),
and the output folder of a run. The command itself, its options and their checks are in
:mod:`.cli`."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

#: How the options of ``simulate`` are named in its messages (:func:`api.run_settings`).
SIMULATE_OPTIONS = dict(time="--time", load="--load", direction="--direction", ramp="--ramp",
                        profile="--profile", motion="--motion", radius="--radius")


SLEW_OPTIONS = dict(time="--time", load="--load", radius="--radius", slew_from="--slew-from",
                    slew_to="--slew-to", ramp="--ramp", motion="--motion slew", profile="--profile")


def simulate_slew(config, time, load, rigid, ramp, out, no_plots, radius, slew_from, slew_to,
                   profile=None):
    """``simulate --motion slew``: one slew, history.csv and slew.png (docs/slewing_motion.md)."""
    import numpy as np

    from .api import load_crane, slew_settings
    from .config.reading import config_name
    from .geometry.footprint import EDGE_NAMES
    from .io.commit import OutputLock, StagedOutput, ensure_writable_dir

    crane = load_crane(config, rigid=rigid)
    st = slew_settings(crane, radius, time, load, slew_from, slew_to, ramp, names=SLEW_OPTIONS,
                       profile=profile)
    lo, hi = (math.degrees(a) for a in (st.slew_from_rad, st.slew_to_rad))
    if out is None:
        out = Path("out") / (f"{config_name(config)}-slew-{lo:g}-{hi:g}deg-{time:g}s-R{radius:g}m"
                             f"{'-rigid' if crane.model.rigid else ''}")
    ensure_writable_dir(out)
    with OutputLock(out):
        sim = crane.slew(radius, time, load, slew_from_deg=lo, slew_to_deg=hi, ramp_s=st.ramp_s,
                         profile=st.profile)
        df = sim.to_dataframe()
        with StagedOutput(out) as stage:
            stage.write_csv("history.csv", df)
            if not no_plots:
                for name, fig in sim.plot().items():
                    stage.save_figure(name, fig)
            else:  # an earlier run's figure would sit beside this run's history as current
                stage.remove("slew.png")
    res = sim.result
    echo = typer.echo
    echo(f"{crane.name}: {st.label()}, then {st.dwell_s:g} s at rest"
         f"{' (rigid boom)' if crane.model.rigid else ''}")
    for k, name in enumerate(EDGE_NAMES):
        m = res.margins_Nm[:, k]
        i = int(np.argmin(m))
        echo(f"  {name:5s} edge: lowest stabilising moment {m[i] / 1e3:10.1f} kN m at t = "
             f"{res.t[i]:.2f} s (psi = {math.degrees(res.psi[i]):.1f} deg)")
    print_pads(sim.pad_forces_N, res.t)
    tips = res.margins_Nm.min(1) <= 0
    if tips.any():
        i = int(np.argmax(tips))
        edge = EDGE_NAMES[int(np.argmin(res.margins_Nm[i]))]
        echo(f"  TIPS over the {edge} edge from t = {res.t[i]:.2f} s (psi = "
             f"{math.degrees(res.psi[i]):.1f} deg)")
    else:
        echo("  stable: every edge's moment > 0 throughout the slew and the rest after it")
    echo(f"  load swing         {df.swing_deg.max():10.2f} deg (max; radial "
         f"{df.swing_radial_deg.abs().max():.2f}, tangential {df.swing_tangential_deg.abs().max():.2f})")
    echo(f"  tip deflection     {1e3 * df.tip_lateral_deflection_m.abs().max():10.1f} mm lateral (max)")
    for w in res.warnings:
        echo(f"  warning: {w}")
    echo(f"  wrote {out}/history.csv" + ("" if no_plots else " and slew.png"))


def simulate_lift_off(crane, config, radius, load, out, no_plots) -> None:
    """``simulate --motion lift_off``: one lift-off, the lift-off chart and the φ table."""
    from .api import LiftOff, lift_off_inputs
    from .config.reading import config_name
    from .dynamics.lift_off import simulate_lift_off
    from .io.commit import OutputLock, StagedOutput, ensure_writable_dir

    radius, load, hoist = lift_off_inputs(crane, radius, load, names=SIMULATE_OPTIONS)
    cfg, model = crane.cfg, crane.model
    if out is None:
        out = Path("out") / f"{config_name(config)}-lift_off-{radius:g}m{'-rigid' if model.rigid else ''}"
    ensure_writable_dir(out)
    with OutputLock(out):
        run = LiftOff(crane, simulate_lift_off(model, radius, load, hoist))
        typer.echo(f"{cfg.name}: lifting off at {len(cfg.chart.radii_m)} chart radii ...", err=True)
        chart = run.chart()
        phi = run.phi_table()
        with StagedOutput(out) as stage:
            stage.write_csv("history.csv", run.to_dataframe())
            stage.write_csv("lift_off_chart.csv", chart, float_format="%.6g")
            stage.write_csv("phi_table.csv", phi, float_format="%.6g")
            if not no_plots:
                for name, fig in run.plot(chart, phi).items():
                    stage.save_figure(name, fig)
            else:  # an earlier run's figures would sit beside this run's tables as current
                for name in ("lift_off.png", "lift_off_chart.png"):
                    stage.remove(name)
    r = run.result
    echo = typer.echo
    echo(f"{cfg.name}: lifting {load:g} kN off the ground at R = {radius:g} m, hook speed "
         f"{hoist.hook_speed_m_s:g} m/s{' (rigid boom)' if model.rigid else ''}")
    echo(f"  rope: {hoist.parts_of_line} falls, k = {r.rope_stiffness_N_m / 1e3:.4g} kN/m over "
         f"{r.hanging_length_m:.2f} m")
    echo(f"  load leaves the ground at t = {r.lift_time_s:.3f} s")
    echo(f"  peak rope force   {r.peak_rope_force_N / 1e3:10.2f} kN: phi = {r.dynamic_factor:.3f}")
    echo(f"  minimum F_A       {r.min_F_A_N / 1e3:10.2f} kN" + ("  TIPS" if r.tips else ""))
    for w in r.warnings:
        echo(f"  note: {w}")
    echo("  lift-off chart: radius_m  static_kN  lifting_off_kN  phi")
    for _, c in chart.iterrows():
        echo(f"  {c.radius_m:22.2f} {c.static_tipping_load_kN:10.2f} {c.lift_off_tipping_load_kN:15.2f}"
             f" {c.phi_at_tipping_load:6.3f}")
    echo(f"  wrote {out}/history.csv, lift_off_chart.csv, phi_table.csv" + ("" if no_plots else " and plots"))


def default_simulate_dir(config: Optional[Path], direction: str, time_s: float, rigid: bool) -> Path:
    """out/<config name>-<direction>-<T>s[-rigid]: one folder per kind of run."""
    from .config.reading import config_name

    return Path("out") / f"{config_name(config)}-{direction}-{time_s:g}s{'-rigid' if rigid else ''}"


def print_summary(res, out: Path, cfg, plots: bool = True, points=(), pads=None) -> None:
    import numpy as np

    s = res.settings
    echo = typer.echo
    echo(f"{cfg.name}: {s.label()}{' (rigid boom)' if res.rigid else ''}")
    i = int(np.argmax(np.abs(res.piston_force_N)))  # a pulling cylinder: negative (tension)
    echo(f"  peak piston force  {res.piston_force_N[i] / 1e3:10.1f} kN at theta = {res.theta_deg[i]:.1f} deg")
    j = int(np.argmin(res.F_A_N))
    echo(f"  minimum F_A        {res.F_A_N[j] / 1e3:10.2f} kN at theta = {res.theta_deg[j]:.1f} deg "
         f"(R = {res.radius_m[j]:.2f} m)")
    tips = res.F_A_N <= 0
    if tips.any():
        th = res.theta_deg[tips]
        echo(f"  TIPS: F_A <= 0 for theta in [{th.min():.1f}, {th.max():.1f}] deg "
             f"(first at t = {res.t[np.argmax(tips)]:.2f} s)")
    else:
        echo("  stable: F_A > 0 throughout the motion")
    echo(f"  tip deflection     {1e3 * np.abs(res.node_deflection_m[:, -1]).max():10.1f} mm (max)")
    if points:
        echo("  plotted boom points: " + ", ".join(f"node {p.node} (s = {p.node_m:.2f} m, {p.station})"
                                                for p in points))
    echo(f"  load swing         {np.degrees(np.abs(res.swing_rad)).max():10.2f} deg (max)")
    if pads is not None:
        print_pads(pads, res.t)
    echo(f"  {res.n_rhs} right-hand-side evaluations")
    for w in res.warnings:
        echo(f"  warning: {w}")
    echo(f"  wrote {out}/history.csv" + (" and plots" if plots else ""))


def print_pads(forces_N, t) -> None:
    """The largest and smallest pad force of a run (docs/lift_planning.md)."""
    import numpy as np

    from .model.pads import PAD_NAMES

    if forces_N is None:
        return
    F = np.where(np.isfinite(forces_N), forces_N, np.nan)
    if not np.isfinite(F).any():
        typer.echo("  pad forces         none: the crane tips over its footprint throughout")
        return
    i, k = np.unravel_index(int(np.nanargmax(F)), F.shape)
    j, m = np.unravel_index(int(np.nanargmin(F)), F.shape)
    typer.echo(f"  largest pad force  {F[i, k] / 1e3:10.1f} kN ({PAD_NAMES[k].replace('_', ' ')}, "
               f"t = {t[i]:.2f} s); smallest {F[j, m] / 1e3:.1f} kN ({PAD_NAMES[m].replace('_', ' ')})")
