"""``crane-chart lift-check``: one lift from a lift file and/or options, checked against the
crane's rating for every case its chart covers, printed on one screen or as JSON
(docs/lift_planning.md §3; the check itself: :mod:`~flexcrane_cli.charts.lift_check`)."""
from __future__ import annotations

import json
import math

import typer

#: How the options of ``lift-check`` are named in its messages.
LIFT_OPTIONS = {"load_kN": "--load", "hook_block_kN": "--hook-block", "slings_kN": "--slings",
                "rigging_kN": "--rigging", "radius_m": "--radius", "slew": "--slew",
                "luffing_time_s": "--luffing-time", "slew_time_s": "--slew-time",
                "mat_size_m": "--mat-size", "allowed_pressure_kPa": "--allowed-pressure"}


def read_lift_file(path) -> dict:
    """The mapping of a lift file (YAML): a regular file, one mapping; ConfigError naming it."""
    from .config.messages import ConfigError
    from .config.reading import _load_yaml_text, read_config_bytes

    try:
        data = read_config_bytes(path)
        mapping = _load_yaml_text(data.decode("utf-8"), str(path))
    except ConfigError as exc:
        raise ConfigError([f"--lift: {p.replace('config file', 'lift file')}" for p in exc.problems],
                          str(path)) from None
    except UnicodeDecodeError:
        raise ConfigError(["--lift: the lift file is not UTF-8 text"], str(path)) from None
    if not isinstance(mapping, dict):
        raise ConfigError([f"--lift: {str(path)!r}: a lift file is one mapping (load_kN: 40, "
                           f"radius_m: 10, ...; docs/lift_planning.md)"])
    return mapping


def run_lift_check(config, lift, options: dict, rigid: bool, as_json: bool) -> int:
    """Check one lift; print it; the exit code (0 GO, 3 NO-GO)."""
    from .api import load_crane
    from .dynamics.warm_up import ensure_compiled

    crane = load_crane(config, rigid=rigid)
    data = read_lift_file(lift) if lift is not None else {}
    from .charts.lift_check import LIFT_KEYS
    from .config.messages import ConfigError

    unknown = [k for k in data if k not in LIFT_KEYS]
    if unknown:
        raise ConfigError([f"--lift: {unknown[0]}: unknown key of a lift; allowed: "
                           f"{', '.join(LIFT_KEYS)} (docs/lift_planning.md)"], str(lift))
    given = {k: v for k, v in options.items() if v is not None}
    names = {k: (LIFT_OPTIONS[k] if k in given or lift is None else f"{k} (--lift)")
             for k in LIFT_OPTIONS}
    data = dict(data, **given)
    ensure_compiled([crane.model], crane.cfg, None if as_json else lambda m: typer.echo(m, err=True))
    check = crane.lift_check(names=names, **data)
    if as_json:
        typer.echo(json.dumps(check.to_dict(), indent=2, ensure_ascii=False))
    else:
        print_check(check)
    return check.exit_code


def print_check(check) -> None:
    """The check on one screen."""
    echo = typer.echo
    p, g, pad = check.plan, check.governing, check.largest_pad
    echo(f"{check.crane_name}: lift check: {check.verdict}" + (f" ({p.description})" if p.description else ""))
    echo(f"  load        {p.load_kN:.2f} kN + hook block {p.hook_block_kN:.2f} + slings "
         f"{p.slings_kN:.2f} + rigging {p.rigging_kN:.2f} = {p.total_kN:.2f} kN "
         f"({p.total_kN / check.gravity_m_s2:.2f} t; the standards count them all as the load)")
    path = (f"{p.radius_from_m:g} m" if p.radius_from_m == p.radius_to_m
            else f"{p.radius_from_m:g} m to {p.radius_to_m:g} m")
    lo, hi = check.sector.range_deg
    slew = f"{lo:g} deg" if lo == hi else f"{lo:g} to {hi:g} deg"
    where = "" if check.sector.name == slew.replace(" deg", "deg") else f" ({check.sector.name})"
    echo(f"  where       radius {path}, slew {slew}{where}, luffing "
         f"{', '.join(f'{t:g}' for t in p.luffing_times_s)} s"
         + (f", slewing in {p.slew_time_s:g} s" if p.slew_time_s is not None else "")
         + f"; {check.boom} boom")
    echo(f"  rating      {check.rating}")
    echo(f"  utilisation {100 * check.utilisation:.1f} % of the rated load {g.rated_load_kN:.2f} kN: "
         f"governing {g.name} at R = {g.radius_m:g} m")
    m = min(check.cases, key=lambda c: c.tipping_factor)
    echo(f"  stability   the lowest tipping load is {m.tipping_factor:.2f} x the load "
         f"({m.tipping_load_kN:.2f} kN, {m.name} at R = {m.radius_m:g} m)")
    if pad is not None:
        line = (f"  pads        largest pad force {pad.max_pad_force_kN:.1f} kN ({pad.max_pad.replace('_', ' ')}, "
                f"psi = {pad.psi_at_max_deg:.1f} deg, {pad.name} at R = {pad.radius_m:g} m)")
        pk = [c.max_pressure_kPa for c in check.cases if math.isfinite(c.max_pressure_kPa)]
        if pk:
            line += f"; pressure {max(pk):.0f} kPa"
        if check.allowed_pressure_kPa is not None:
            line += (f" (allowed {check.allowed_pressure_kPa:g} kPa: a square mat of at least "
                     f"{check.required_mat_side_m:.2f} m)")
        echo(line)
    echo("  validity    " + ("ok (no flag at the lift's load)" if not check.flags
                            else "; ".join(check.flags) + " (docs/model.md §7)"))
    echo("  case                                                radius_m  tipping_kN  rated_kN  utilisation")
    for c in sorted(check.cases, key=lambda c: -c.utilisation)[:12]:
        echo(f"  {c.name[:50]:50s} {c.radius_m:8.2f} {c.tipping_load_kN:11.2f} "
             f"{c.rated_load_kN:9.2f} {100 * c.utilisation:10.1f} %")
    if len(check.cases) > 12:
        echo(f"  ... {len(check.cases) - 12} more cases (--json lists them all)")
    for r in check.reasons:
        echo(f"  NO-GO: {r}")
