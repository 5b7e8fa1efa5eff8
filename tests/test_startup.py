"""Start-up (docs/speed.md, Start-up): what the light commands import, and the preflight's
scipy-free model against the full one. No timing here (benchmarks/bench_startup.py times)."""
from __future__ import annotations

import copy
import os
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from flexcrane_cli.model.beam import family_modes
from flexcrane_cli.charts.preflight import preflight_model, preflight_problems, unloaded_moment_Nm
from flexcrane_cli.config.reading import parse_config
from flexcrane_cli.model.lowest_mode import FAMILIES, first_family_mode, first_modes
from flexcrane_cli.model.crane import build_model
from flexcrane_cli.dynamics.simulate import output_times_s, settings_from_config

ROOT = Path(__file__).resolve().parents[1]
COLES = ROOT / "configs" / "coles930.yaml"
DEMO = ROOT / "configs" / "demo_rear_pull.yaml"

#: Never needed to print help, the version, the schema or to validate a crane.
HEAVY = ("scipy", "pandas", "matplotlib", "numba", "dask")
COMMANDS = ("simulate", "modes", "sweep", "luffing-time", "report", "validate", "schema")

# Runs the typer app in this process, as the console script does, then lists the modules.
_PROBE = """
import json, sys
from flexcrane_cli.cli import app
try:
    app(sys.argv[1:], prog_name="crane-chart")
except SystemExit as exc:
    code = exc.code
print("\\nMODULES " + json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


def loaded_top_level(*args: str) -> tuple[int, set[str]]:
    """(exit code, top-level packages imported) of ``crane-chart ARGS`` in a fresh process."""
    proc = subprocess.run([sys.executable, "-c", _PROBE, *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    line = proc.stdout.rsplit("\nMODULES ", 1)[-1]
    found = json.loads(line)
    return found["code"], {m.split(".")[0] for m in found["modules"]}


def test_importing_the_cli_loads_only_typer():
    proc = subprocess.run([sys.executable, "-c", "import json, sys, flexcrane_cli.cli; "
                           "print(json.dumps(sorted(sys.modules)))"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    top = {m.split(".")[0] for m in json.loads(proc.stdout)}
    assert "typer" in top
    assert not top & {*HEAVY, "numpy", "pydantic", "yaml"}, sorted(top & {*HEAVY, "numpy", "pydantic", "yaml"})


@pytest.mark.parametrize("args", [("--help",), ("--version",), ("schema",)]
                         + [(c, "--help") for c in COMMANDS])
def test_help_version_and_schema_load_nothing_heavy(args):
    code, top = loaded_top_level(*args)
    assert code in (0, None)
    assert not top & set(HEAVY), sorted(top & set(HEAVY))
    if args[0] in ("--help", "--version", "schema"):
        assert "numpy" not in top


def test_validate_loads_no_scipy_pandas_matplotlib():
    code, top = loaded_top_level("validate", str(COLES), str(DEMO))
    assert code in (0, None)
    assert not top & set(HEAVY), sorted(top & set(HEAVY))


# --- the preflight's model: lowest_mode (numpy, inverse iteration) vs beam (scipy) -----------
def _variants():
    base = yaml.safe_load(COLES.read_text())
    linear = copy.deepcopy(base)
    linear["boom"]["theory"] = "linear"
    fine = copy.deepcopy(base)
    fine["boom"]["elements_per_segment"] = [4, 4, 20]
    no_axial = copy.deepcopy(base)
    no_axial["boom"]["modes"].update(axial=0, bending_tip_span=4)
    return {"coles930": base, "linear": linear, "fine_mesh": fine, "no_axial": no_axial,
            "demo": yaml.safe_load(DEMO.read_text())}


VARIANTS = _variants()


@pytest.mark.parametrize("name", list(VARIANTS))
def test_first_mode_of_each_family_matches_scipy_generalised_solver(name):
    """Two formulations of K χ = ω² M χ: scipy's generalised eigh (beam.family_modes) and the
    inverse iteration on K⁻¹M (lowest_mode)."""
    fe = build_model(parse_config(VARIANTS[name]), rigid=True).boom.fe
    modes = first_modes(fe, {f: 1 for f in FAMILIES})
    assert modes.family == list(FAMILIES)
    for k, fam in enumerate(FAMILIES):
        ref = family_modes(fe, fam, 1)
        assert modes.omega_rad_s[k] == pytest.approx(ref.omega_rad_s[0], rel=1e-9)
        chi, chi_ref = modes.shapes[:, k], ref.shapes[:, 0]
        assert np.abs(chi - chi_ref).max() <= 1e-8 * np.abs(chi_ref).max()  # same sign rule
        assert chi @ fe.mass @ chi == pytest.approx(1.0, rel=1e-10)  # mass-normalised


def test_first_modes_of_a_uniform_boom_match_the_closed_forms():
    """Uniform section: axial rod fixed-free over A0-C, ω = (π/2)√(E/ρ)/L; Euler–Bernoulli
    spans hinged-clamped (A0-A, β₁L = 3.9266) and clamped-free (A-C, β₁L = 1.8751),
    ω = (β₁L)²√(EI/ρA)/L². Consistent-mass FE: from above, converging as the mesh refines."""
    data = copy.deepcopy(VARIANTS["coles930"])
    for station in data["boom"]["stations"]:
        station.update(height_m=0.5, width_m=0.4)
    data["boom"]["elements_per_segment"] = [4, 8, 24]
    cfg = parse_config(data)
    fe = build_model(cfg, rigid=True).boom.fe
    A, I = (float(x[0]) for x in fe.spec.section_at(np.array([1.0])))
    E, rho, b = cfg.boom.youngs_modulus_Pa, cfg.boom.density_kg_m3, cfg.boom
    bend = np.sqrt(E * I / (rho * A))
    exact = {"axial": (np.pi / 2) * np.sqrt(E / rho) / b.length_m,
             "bending_foot_span": 3.926602312**2 * bend / b.bracket_station_m**2,
             "bending_tip_span": 1.875104069**2 * bend / (b.length_m - b.bracket_station_m)**2}
    modes = first_modes(fe, {f: 1 for f in FAMILIES})
    for fam, omega, rel in zip(modes.family, modes.omega_rad_s, (2e-4, 2e-5, 1e-7)):
        assert exact[fam] <= omega <= exact[fam] * (1 + rel), fam


def test_first_modes_converge_from_above_on_refined_meshes():
    """The tapered COLES boom: each family's first frequency decreases with every refinement
    (Rayleigh–Ritz upper bounds), also on meshes where a dense solver has lost the digits."""
    data = copy.deepcopy(VARIANTS["coles930"])
    previous = None
    for k in (1, 2, 4, 8, 16):
        data["boom"]["elements_per_segment"] = [2 * k, 2 * k, 8 * k]
        fe = build_model(parse_config(data), rigid=True).boom.fe
        omega = first_modes(fe, {f: 1 for f in FAMILIES}).omega_rad_s
        if previous is not None:
            # upper bounds: never above the coarser mesh's; once the true decrease (4th order,
            # ~1e-9 at k = 16 on the tip span) meets the round-off of the fine mesh's eigenvalue
            # (condition ~ n^4 eps, measured 6e-11 here), equal within 1e-9 counts as converged
            assert np.all(omega <= previous * (1 + 1e-9)), (k, omega, previous)
        previous = omega


def test_first_family_mode_of_a_two_mass_chain():
    """Closed form: masses m, m on springs k (wall-m-m), ω² = (3 − √5)/2 · k/m."""
    k, m = 3.0e4, 2.0
    lam, chi = first_family_mode(np.array([[2 * k, -k], [-k, k]]), np.diag([m, m]))
    assert lam == pytest.approx((3 - np.sqrt(5)) / 2 * k / m, rel=1e-12)
    assert chi[1] / chi[0] == pytest.approx((1 + np.sqrt(5)) / 2, rel=1e-12)


@pytest.mark.parametrize("name", list(VARIANTS))
def test_preflight_model_has_the_full_models_lowest_frequency_and_statics(name):
    """The reduced set's lowest mode (tip-force correction included) and the unloaded moment;
    the moment uses the same mass cloud and rods, so its equality is bookkeeping."""
    cfg = parse_config(VARIANTS[name])
    full, light = build_model(cfg), preflight_model(cfg)
    assert light.boom.n_modes > 0
    assert light.boom.modes.frequency_Hz.min() == pytest.approx(
        full.boom.modes.frequency_Hz.min(), rel=1e-9)
    theta = np.radians(np.linspace(*cfg.motion.working_range_deg, 41))
    np.testing.assert_allclose(unloaded_moment_Nm(light, theta), unloaded_moment_Nm(full, theta),
                               rtol=1e-12)
    for T in cfg.motion.times_s:
        st = settings_from_config(cfg, motion_time_s=float(T))
        assert len(output_times_s(light, st)) == len(output_times_s(full, st))


def test_preflight_refuses_a_grid_set_by_the_lowest_mode_as_the_full_model_does():
    """T = 3990 s at output_step_s 0.02 s (the largest verified step, docs/numerics.md) passes
    the config's own check (199 500 steps), but the boom's lowest mode (5.1 Hz, 10 steps a
    period) needs about 202 700 > 200 000 steps."""
    data = copy.deepcopy(VARIANTS["coles930"])
    data["motion"].update(times_s=[3990.0], ramp_s_by_time={})
    data["solver"]["output_step_s"] = 0.02
    cfg = parse_config(data)
    problems = preflight_problems(cfg, preflight_model(cfg))
    assert problems == preflight_problems(cfg, build_model(cfg))
    assert len(problems) == 1 and problems[0].startswith("motion.times_s[0]: 3990: needs")
    assert "lowest mode 5.08 Hz" in problems[0]
    data["boom"]["rigid"] = True  # a rigid boom: only the step itself bounds the grid
    rigid = parse_config(data)
    assert preflight_problems(rigid, preflight_model(rigid)) == []


def test_simulate_without_plots_loads_no_plotting(tmp_path):
    """``simulate --no-plots`` writes history.csv only: neither matplotlib (the names of the
    figures it removes are in io/figure_names.py) nor scipy.signal (~1 s to import; imported
    by the spectrum functions that use it) nor pandas (history.csv is written from its columns,
    io/csv_table.py) is loaded (docs/speed.md, issue 22)."""
    proc = subprocess.run([sys.executable, "-c", _PROBE, "simulate", "--rigid", "--time", "10",
                           "--no-plots", "--out", str(tmp_path / "run")], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    found = json.loads(proc.stdout.rsplit("\nMODULES ", 1)[-1])
    assert found["code"] in (0, None), proc.stderr
    assert (tmp_path / "run" / "history.csv").is_file()
    mods = set(found["modules"])
    assert not {m.split(".")[0] for m in mods} & {"matplotlib", "PIL", "pandas"}
    assert "scipy.signal" not in mods


@pytest.mark.parametrize("args", [("simulate", "--rigid", "--time", "10", "--no-plots"),
                                  ("modes", "--step-deg", "25")])
def test_one_process_commands_use_one_blas_thread(tmp_path, args):
    """``simulate`` and ``modes`` ask OpenBLAS for one thread before numpy loads (their dense
    problems are small; cli._one_blas_thread, docs/speed.md), unless the user chose."""
    probe = ("import os, sys\nfrom flexcrane_cli.cli import app\ntry:\n    app(sys.argv[1:], "
             "prog_name='crane-chart')\nexcept SystemExit:\n    pass\n"
             "print('\\nBLAS', os.environ.get('OPENBLAS_NUM_THREADS'))")
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    for given, expected in ((None, "1"), ("2", "2")):
        if given:
            env["OPENBLAS_NUM_THREADS"] = given
        proc = subprocess.run([sys.executable, "-c", probe, *args, "--out", str(tmp_path / "o")],
                              cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
        assert proc.stdout.rsplit("\nBLAS ", 1)[-1].strip() == expected, proc.stderr
