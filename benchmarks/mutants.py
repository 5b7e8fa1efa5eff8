"""Mutation testing of the physics (docs/mutation_testing.md): a curated list of plausible bugs,
each applied on its own to a copy of the repository; the tests that should see it run on that
copy with a time limit; killed or survived is recorded.

    python benchmarks/mutants.py --list               # the mutants
    python benchmarks/mutants.py B1 B2 B3 B4 B5       # some (here: the issue-23 blind spots)
    python benchmarks/mutants.py                      # all (hours on 2 shared cores: nice it)
    python benchmarks/mutants.py --markdown FILE      # the kill table of a results file

Every mutant's tests run in two phases: first the tests that check something independent
(``-x``: the first failure decides), then, only if those all pass, the twin, identity and
recorded-value checks (:data:`NOT_INDEPENDENT`). Outcomes:

* ``killed``: an independent test failed (an assertion or an error);
* ``killed (twin)``: only a twin / identity / recorded-value check failed (the bug is seen only
  by comparing the code with a second copy of itself or with its own earlier output);
* ``killed (time limit)``: only the per-test time limit (pytest-timeout) ended a test;
* ``survived``: every selected test passed; ``hung``: the mutant's own wall-time limit ended
  the run; ``error``: the mutation did not apply or the tests could not start.

Run it before a release (README "Verification"); after changing a mutated line, update its
``old`` text (the script refuses a mutation that does not match exactly). The copy lives in
``--work`` (default /tmp/flexcrane-mutants) and is synced from the working tree at the start
of a run (later edits of the tree do not reach a run in progress);
numba's cache of the unmutated engine is kept there (``.numba_cache``), a mutant of the
compiled engine compiles into a cache of its own that is deleted afterwards.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Tests that compare the code with a second copy of the same formulas (twin), check an identity
#: of the code with itself, or compare with its own recorded output: a kill that rests only on
#: these is marked. Value: (kind, areas for which the test is an independent check).
NOT_INDEPENDENT = {
    "tests/test_compiled_engine.py::test_compiled_matches_scipy_radau_at_tight_tolerance":
        ("twin: the equations in numba and in numpy", {"integrator"}),
    "tests/test_compiled_engine.py::test_compiled_matches_scipy_radau_at_default_tolerance":
        ("twin: the equations in numba and in numpy", {"integrator"}),
    "tests/test_compiled_engine.py::test_compiled_resultants_match_the_numpy_jack_reaction":
        ("twin: compiled and numpy F_A, the same mass points", set()),
    "tests/test_compiled_engine.py::test_compiled_sector_moments_match_numpy":
        ("twin: compiled and numpy chassis moments", set()),
    "tests/test_compiled_engine.py::test_compiled_drive_matches_the_vectorised_drive":
        ("twin: the drive in numba and in numpy", set()),
    "tests/test_compiled_engine.py::test_batch_rows_are_independent": ("identity", set()),
    "tests/test_compiled_engine.py::test_reference_runs_do_their_recorded_work":
        ("recorded: the work of reference runs", set()),
    "tests/test_compiled_engine.py::test_max_steps_ends_a_runaway_run_with_one_clear_error":
        ("recorded: the 10 s run within 1000 steps (it needs 912)", set()),
    "tests/test_dynamics.py::test_jack_reaction_eq21_equals_dalembert":
        ("identity: two balances of the same mass points", set()),
    "tests/test_dynamics.py::test_batched_loads_equal_single": ("identity", set()),
    "tests/test_dynamics.py::test_fast_jack_reaction_path_equals_eq21":
        ("twin: invariant integrals and joint forces of the same masses", set()),
    "tests/test_slewing.py::test_psi0_front_edge_is_eq21": ("identity", set()),
    "tests/test_slewing.py::test_slew_axis_loads_match_joint_forces":
        ("twin: compiled moments and numpy joint forces", set()),
    "tests/test_slewing.py::test_psi0_rigid_chart_equals_planar_chart": ("identity", set()),
    "tests/test_slewing.py::test_flexible_sector_search_psi0_is_planar_search": ("identity", set()),
    "tests/test_slewing.py::test_chassis_moments_survive_batch_splitting": ("identity", set()),
    "tests/test_search.py::test_search_reproduces_the_repository_chart_with_few_simulations":
        ("recorded: the committed chart", set()),
    "tests/test_sweep.py::test_repository_charts_are_reproduced": ("recorded: the committed charts", set()),
    "tests/test_any_crane.py::test_demo_charts_are_reproduced": ("recorded: the committed charts", set()),
}

_ENGINE = ["tests/test_compiled_engine.py", "tests/test_dynamics.py", "tests/test_augmented.py",
           "tests/test_second_order.py"]
#: The tests run for a mutant of each area (independent ones first in each file's order).
TESTS = {
    "integrator": _ENGINE,
    "compiled equations": _ENGINE + ["tests/test_tipping.py"],
    "compiled F_A": ["tests/test_tipping.py", "tests/test_search.py", "tests/test_slewing.py",
                     "tests/test_augmented.py", "tests/test_compiled_engine.py",
                     "tests/test_dynamics.py"],
    "equations": ["tests/test_dynamics.py", "tests/test_second_order.py", "tests/test_modal.py",
                  "tests/test_augmented.py", "tests/test_compiled_engine.py"],
    "forces": ["tests/test_dynamics.py", "tests/test_lmi.py", "tests/test_slewing.py",
               "tests/test_tipping.py", "tests/test_augmented.py", "tests/test_compiled_engine.py"],
    "beam": ["tests/test_beam.py", "tests/test_sections.py", "tests/test_modal.py",
             "tests/test_second_order.py", "tests/test_dynamics.py"],
    "motion": ["tests/test_motion_definitions.py", "tests/test_dynamics.py",
               "tests/test_compiled_engine.py", "tests/test_augmented.py"],
    "geometry": ["tests/test_dynamics.py", "tests/test_tipping.py", "tests/test_lmi.py",
                 "tests/test_augmented.py"],
    "settings": ["tests/test_dynamics.py", "tests/test_compiled_engine.py", "tests/test_hostile.py"],
    "tipping": ["tests/test_tipping.py", "tests/test_search.py", "tests/test_rated_chart.py",
                "tests/test_slewing.py"],
    "chart": ["tests/test_rated_chart.py", "tests/test_tipping.py", "tests/test_output.py",
              "tests/test_search.py"],
    "slewing": ["tests/test_slewing.py"],
    "lmi": ["tests/test_lmi.py"],
    "safe luffing": ["tests/test_luffing_time.py"],
    "config": ["tests/test_config.py", "tests/test_config_errors.py", "tests/test_schema.py",
               "tests/test_hostile.py"],
}


@dataclass(frozen=True)
class Mutant:
    id: str
    area: str
    path: str  # relative to the repository
    old: str  # exact text, ``count`` times in the file
    new: str
    what: str
    count: int = 1


R = "flexcrane_cli/dynamics/compiled_resultants.py"  # the compiled F_A resultants
C, S, E, F, B = ("flexcrane_cli/dynamics/compiled.py", "flexcrane_cli/dynamics/simulate.py",
                 "flexcrane_cli/dynamics/equations.py", "flexcrane_cli/dynamics/forces.py",
                 "flexcrane_cli/model/beam.py")
MUTANTS = [
    # --- the blind spots of issue 23 -----------------------------------------------------------
    Mutant("B1", "integrator", C, "return min(1.0, multiplier) * error_norm ** -0.25",
           "return min(1.0, multiplier) * error_norm ** -0.5",
           "step controller exponent -1/2 instead of -1/4 (accurate, 50 % more work)"),
    Mutant("B2", "integrator", C, "E = np.array([-13 - 7 * S6, -13 + 7 * S6, -1.0]) / 3",
           "E = np.array([-13 - 7 * S6, -13 + 7 * S6, -1.0]) / 30",
           "error estimate 10x too small (a runaway number of steps)"),
    Mutant("B3", "compiled F_A", R,
           "a1x = Sax - 2 * w * Svy - wd * Sqy - w * w * Sqx\n"
           "    a1y = Say + 2 * w * Svx + wd * Sqx - w * w * Sqy",
           "a1x = Sax + 2 * w * Svy - wd * Sqy - w * w * Sqx\n"
           "    a1y = Say - 2 * w * Svx + wd * Sqx - w * w * Sqy",
           "sign of the boom cloud's Coriolis term in the compiled F_A resultant"),
    Mutant("B4", "integrator", S, "float(settings.rtol), float(settings.atol), drive_parameters",
           "1e-5, 1e-7, drive_parameters", "the compiled engine ignores solver.rtol and solver.atol"),
    Mutant("B5", "chart", "flexcrane_cli/charts/chart.py",
           "i = int(np.searchsorted(r, radius_m - 1e-9))",
           "i = max(int(np.searchsorted(r, radius_m + 1e-9, side=\"right\")) - 1, 0)",
           "the rated chart read at the row of the next smaller radius"),
    # --- compiled engine: integrator ------------------------------------------------------------
    Mutant("I1", "integrator", C, "J[i, j] = (ftmp[i] - f[i]) / h", "J[i, j] = (ftmp[i] - f[i]) / (2 * h)",
           "finite-difference Jacobian half its value (Newton converges slowly)"),
    Mutant("I2", "integrator", C,
           "Q[q, j] = Z[0, q] * P_[0, j] + Z[1, q] * P_[1, j] + Z[2, q] * P_[2, j]",
           "Q[q, j] = Z[0, q] * P_[0, j] + Z[1, q] * P_[1, j]",
           "dense output without the third stage (outputs between steps wrong)"),
    Mutant("I3", "integrator", C, "h_abs *= max(MIN_FACTOR, safety * factor)",
           "h_abs *= max(MIN_FACTOR, factor)", "no safety factor after a rejected step"),
    Mutant("I4", "integrator", C, "recompute_jac = n_iter > 2 and rate > 1e-3",
           "recompute_jac = False", "the Jacobian is never refreshed after slow Newton convergence"),
    # --- compiled engine: equations and F_A -----------------------------------------------------
    Mutant("CE1", "compiled equations", C, "    wx = (-2 * thd * vCy - thdd * qCy - thd2 * qCx + elldd * sr - cC",
           "    wx = (2 * thd * vCy - thdd * qCy - thd2 * qCx + elldd * sr - cC",
           "sign of the tip's Coriolis term in the load's equation (compiled)"),
    Mutant("CE2", "compiled equations", C,
           "+ m_load * (bx_i * work[ob + j] + py_i * phi_tip[1, j]))",
           "+ m_load * (bx_i * work[ob + j]))",
           "the load's mass matrix without its y part (compiled)"),
    Mutant("CE3", "compiled equations", C, "thdd = (sdd - d2s * thd * thd) / ds",
           "thdd = (sdd + d2s * thd * thd) / ds", "sign in the boom's angular acceleration (compiled drive)"),
    Mutant("CF1", "compiled F_A", R, "jterm[0] = gp[15] * wd", "jterm[0] = 0.0 * gp[15] * wd",
           "the bracket's rotary inertia dropped from the compiled F_A"),
    Mutant("CF2", "compiled F_A", R, "an = xa * bdd + 2 * xda * bd", "an = xa * bdd + xda * bd",
           "the piston's Coriolis term halved in the compiled F_A"),
    Mutant("CF3", "compiled F_A", R, "a0x += ell * phidd * et1x", "a0x -= ell * phidd * et1x",
           "sign of the swing acceleration (x) of the hook load in the compiled F_A"),
    Mutant("CF4", "compiled F_A", R, "Sqx = ci[1] + pxe - 0.5 * Gee", "Sqx = ci[1] + pxe - Gee",
           "foreshortening of the cloud doubled in the compiled F_A"),
    # --- numpy equations, settings --------------------------------------------------------------
    Mutant("E1", "equations", E,
           "b.fs_weight + mL[:, None, None] * b.fs_tip)",
           "b.fs_weight + 0.0 * b.fs_tip)",
           "static sag without the hook load's P-delta term"),
    Mutant("E2", "equations", E,
           "f = -g * (ghat1 @ np.stack([b.p_x, b.p_y])) - (mL[:, None] * g) * (ghat1 @ b.phi_tip)",
           "f = -g * (ghat1 @ np.stack([b.p_x, b.p_y])) + (mL[:, None] * g) * (ghat1 @ b.phi_tip)",
           "sign of the hook load in the static equilibrium"),
    Mutant("ST1", "settings", S, "atol=cfg.solver.atol, output_step_s", "atol=cfg.solver.rtol, output_step_s",
           "solver.atol read from solver.rtol"),
    Mutant("ST2", "settings", S, "            dt = min(dt, 1.0 / (STEPS_PER_PERIOD * f_low))",
           "            dt = min(dt, 10.0 / (STEPS_PER_PERIOD * f_low))",
           "output grid one step per period of the boom's lowest mode"),
    # --- forces (numpy post-processing) ---------------------------------------------------------
    Mutant("F1", "forces", F, "f_n = cyl.inertia_weight_moment(B0, g) / s",
           "f_n = -cyl.inertia_weight_moment(B0, g) / s", "sign of the cylinder's normal force at D"),
    Mutant("F2", "forces", F, "(x * bdd + 2 * xd * bd)[:, None] * n", "(x * bdd + xd * bd)[:, None] * n",
           "the piston's Coriolis term halved (numpy)"),
    Mutant("F3", "forces", F, "- F_B0[..., 1] * g.arm_B2_m + model.chassis_moment_Nm",
           "+ F_B0[..., 1] * g.arm_B2_m + model.chassis_moment_Nm", "sign of F_B0,y's arm in eq. (21)"),
    Mutant("F4", "forces", F, "J_oil = m_oil * (3 * model.oil_radius_m**2 + s_head**2) / 12.0",
           "J_oil = m_oil * (3 * model.oil_radius_m**2 + s_head**2) / 3.0",
           "oil column's moment of inertia 4x too large"),
    Mutant("F5", "forces", F, "a1 = qdd + 2 * w * _j(qd) + wd * _j(q) - w**2 * q",
           "a1 = qdd + w * _j(qd) + wd * _j(q) - w**2 * q", "the boom cloud's Coriolis term halved (numpy)"),
    Mutant("F6", "forces", F, "piston_force = m3 * ((cyl.a[:, 0] + _gravity(g)) * e).sum(-1) - (F_D * e).sum(-1)",
           "piston_force = m3 * ((cyl.a[:, 0] + _gravity(g)) * e).sum(-1) + (F_D * e).sum(-1)",
           "sign of F_D in the piston force"),
    # --- beam, sections, geometry, motion -------------------------------------------------------
    Mutant("M1", "beam", B, "3 * xi**2 - 2 * xi**3, L * (-xi**2 + xi**3)]", "3 * xi**2 - 2 * xi**3, L * (xi**2 - xi**3)]",
           "sign of the second node's rotation shape function"),
    Mutant("M2", "beam", B, "np.einsum(\"eg,egi,egj->eij\", E * A * wl, dnu, dnu)",
           "np.einsum(\"eg,egi,egj->eij\", E * I * wl, dnu, dnu)", "axial stiffness with I instead of A"),
    Mutant("M3", "beam", B, "return 2 * zeta * w1 * w2 / (w1 + w2), 2 * zeta / (w1 + w2)",
           "return zeta * w1 * w2 / (w1 + w2), 2 * zeta / (w1 + w2)", "Rayleigh alpha half its value"),
    Mutant("M4", "beam", B, "xi_g, w_g = 0.5 * (xi_g + 1.0), 0.5 * w_g", "xi_g, w_g = 0.5 * (xi_g + 1.0), w_g",
           "Gauss weights doubled (mass and stiffness x2: same frequencies)"),
    Mutant("M5", "beam", "flexcrane_cli/model/sections.py", "return a_out - a_in, i_out - i_in",
           "return a_out - a_in, i_out - 0.9 * i_in", "second moment of area: the hole's I 10 % short"),
    Mutant("G1", "geometry", "flexcrane_cli/geometry/linkage.py",
           "s_ddot = (e * aD).sum(-1) + s * beta_dot**2", "s_ddot = (e * aD).sum(-1) - s * beta_dot**2",
           "sign of the centripetal term in the stroke acceleration"),
    Mutant("MO1", "motion", "flexcrane_cli/dynamics/motion.py",
           "a_up = (1 - np.cos(TWO_PI * t / t1)) / t1", "a_up = (1 + np.cos(TWO_PI * t / t1)) / t1",
           "cycloidal ramp acceleration (numpy profile)"),
    # --- tipping, chart, slewing, LMI, safe luffing, config -------------------------------------
    Mutant("T1", "tipping", "flexcrane_cli/charts/tipping.py",
           "moment += model.bracket.mass_kg * (geo.A0[0] + model.bracket.centroid_m * np.cos(ang) - x_ref_m)",
           "moment += model.bracket.mass_kg * (geo.A0[0] + model.bracket.centroid_m * np.sin(ang) - x_ref_m)",
           "the bracket's arm in the static tipping load"),
    Mutant("T2", "tipping", "flexcrane_cli/charts/tipping.py",
           "secant = lo + (hi - lo) * g_lo / (g_lo - g_hi)", "secant = lo + (hi - lo) * g_hi / (g_lo - g_hi)",
           "wrong regula falsi in the tipping search (still converges, more simulations)"),
    Mutant("T3", "tipping", "flexcrane_cli/charts/tipping.py",
           "            vals = np.minimum(vals, at)\n", "            vals = vals\n",
           "g_R without F_A interpolated at theta_R"),
    Mutant("T4", "tipping", "flexcrane_cli/charts/tipping.py",
           "rated = t * (stability_percent / 100.0)", "rated = t / (stability_percent / 100.0)",
           "stability percent divides instead of multiplies"),
    Mutant("CH1", "chart", "flexcrane_cli/charts/chart.py",
           "stepped = np.fmin.accumulate(np.where(np.isnan(rated), np.inf, rated))",
           "stepped = np.where(np.isnan(rated), np.inf, rated)",
           "no running minimum: a rated value rises with the radius"),
    Mutant("CH2", "chart", "flexcrane_cli/charts/chart.py",
           "k = at.tipping_load_kN.astype(float).idxmin()", "k = at.tipping_load_kN.astype(float).idxmax()",
           "the envelope takes the highest curve"),
    Mutant("SL1", "slewing", "flexcrane_cli/charts/slewing.py",
           "return np.where(has_min, -1.0, ends.min(0)), np.where(has_max, 1.0, ends.max(0))",
           "return np.where(has_min, -1.0, ends.max(0)), np.where(has_max, 1.0, ends.max(0))",
           "the lowest cos over a sector from the wrong end"),
    Mutant("SL2", "slewing", "flexcrane_cli/charts/slewing.py",
           "M = np.asarray(M_S_Nm) - (W * (fp.turning_x_m - fp.slew_axis_x_plane_m)).sum()",
           "M = np.asarray(M_S_Nm) + (W * (fp.turning_x_m - fp.slew_axis_x_plane_m)).sum()",
           "sign of the turning weights' moment"),
    Mutant("SL3", "slewing", "flexcrane_cli/charts/sectors.py",
           "return theta, M[:, 0] - M[:, 1], M[:, 0]", "return theta, M[:, 1] - M[:, 0], M[:, 0]",
           "sign of the vertical force from the two moment histories"),
    Mutant("L1", "lmi", "flexcrane_cli/charts/lmi.py",
           "return math.pi * cfg.cylinder.inner_diameter_m ** 2 / 4",
           "return math.pi * cfg.cylinder.outer_diameter_m ** 2 / 4", "piston area from the tube's outer diameter"),
    Mutant("L2", "lmi", "flexcrane_cli/charts/lmi.py", "min(F_R_rest + excursion.min(), F_R)",
           "min(F_R_rest + excursion.max(), F_R)", "the LMI band's lower end from the largest excursion"),
    Mutant("SF1", "safe luffing", "flexcrane_cli/charts/safe_luffing.py", "samples[k][T] = v - margin_N",
           "samples[k][T] = v + margin_N", "the safety margin added instead of subtracted"),
    Mutant("SF2", "safe luffing", "flexcrane_cli/charts/safe_luffing.py",
           "            j = unsafe[-1]\n            lo, hi = Ts[j], Ts[j + 1]",
           "            j = unsafe[0]\n            lo, hi = Ts[j], Ts[j + 1]",
           "bracket after the first unsafe time instead of the last"),
    Mutant("CFG1", "config", "flexcrane_cli/config/description.py", "rtol: Number = Field(1e-4, gt=0, lt=1)",
           "rtol: Number = Field(1e-4, gt=0)", "solver.rtol >= 1 accepted"),
    Mutant("CFG2", "config", "flexcrane_cli/config/checks.py", "        if 2 * r >= t_s:\n",
           "        if r >= t_s:\n", "a motion time shorter than its two ramps accepted"),
]


def sync(work: Path) -> None:
    """Copy the repository's files (tracked and new, not ignored) into ``work``, keeping their
    modification times (numba's cache is valid for a source whose stamp is unchanged)."""
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
                           cwd=ROOT, check=True, capture_output=True).stdout.decode().split("\0")
    for rel in filter(None, files):
        src, dst = ROOT / rel, work / rel
        if not src.is_file():
            continue
        if dst.exists() and dst.stat().st_mtime == src.stat().st_mtime and dst.stat().st_size == src.stat().st_size:
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst)


def _split(files: list[str], area: str) -> tuple[list[str], list[str]]:
    """(arguments of the independent phase, node ids of the twin phase)."""
    twins = [k for k, (_, indep) in NOT_INDEPENDENT.items()
             if k.split("::")[0] in files and area not in indep]
    return files + [a for t in twins for a in ("--deselect", t)], twins


def run_pytest(work: Path, args: list[str], env: dict, per_test_s: float, limit_s: float,
               stop: bool = True) -> dict:
    """One pytest run in ``work``: returncode, failed node ids with their reasons, wall time."""
    cmd = [sys.executable, "-m", "pytest", "-q", *(["-x"] if stop else []), "-p", "no:cacheprovider",
           "-rfE", "-o", f"timeout={per_test_s:g}", *args]
    env = dict(env, COLUMNS="400")  # the short summary keeps the failure's reason
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=work, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    hung = False
    try:
        out, _ = proc.communicate(timeout=limit_s)
    except subprocess.TimeoutExpired:
        hung = True
    finally:  # also when this script is interrupted: no test run outlives it
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    if hung:
        out, _ = proc.communicate()
    failed = re.findall(r"^(?:FAILED|ERROR) (.+?)(?: - (.*))?$", out, re.M)  # ids may hold spaces
    return dict(returncode=proc.returncode, hung=hung, wall_s=time.perf_counter() - t0,
                failed=[(n, (r or "")[:200]) for n, r in failed], tail=out[-1500:])


def run_mutant(m: Mutant, work: Path, per_test_s: float, limit_s: float, files=None,
               stop: bool = True) -> dict:
    """Apply ``m`` in ``work``, run its tests (``files``: instead of its area's), restore.
    ``stop``: each phase ends at its first failure; else every selected test runs."""
    target = work / m.path
    original, stamp = target.read_text(), target.stat()  # the synced copy, not the live tree
    if original.count(m.old) != m.count:
        return dict(outcome="error", detail=f"'old' found {original.count(m.old)} times in {m.path}")
    env = dict(os.environ, PYTHONPATH=str(work), MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    own_cache = m.path.endswith("compiled.py")
    env["NUMBA_CACHE_DIR"] = (tempfile.mkdtemp(prefix="numba-mutant-") if own_cache
                              else str(work / ".numba_cache"))
    files = files or TESTS[m.area]
    first, twins = _split(files, m.area)
    result = dict(outcome="survived", failed=[], phases=[])
    try:
        target.write_text(original.replace(m.old, m.new))
        t0 = time.perf_counter()
        for phase, args in (("independent", first), ("twin", twins)):
            if not args:
                continue
            r = run_pytest(work, args, env, per_test_s, max(60.0, limit_s - (time.perf_counter() - t0)),
                           stop)
            result["phases"].append(dict(phase=phase, **{k: r[k] for k in ("returncode", "wall_s", "failed")}))
            if r["hung"]:
                result.update(outcome="hung", detail=f"wall-time limit {limit_s:g} s", tail=r["tail"])
                break
            if r["returncode"] in (0, 5):
                continue
            if not r["failed"]:
                result.update(detail=f"{phase}: pytest exit {r['returncode']}", tail=r["tail"])
                if result["outcome"] == "survived":
                    result["outcome"] = "error"
                break
            result["failed"] += r["failed"]
            if result["outcome"] == "survived":
                timeout_only = all("Timeout" in reason for _, reason in r["failed"])
                result["outcome"] = ("killed (time limit)" if timeout_only else
                                     "killed" if phase == "independent" else "killed (twin)")
            if stop:
                break
        result["wall_s"] = round(time.perf_counter() - t0, 1)
    finally:  # the original text and modification time (numba's cache stays valid)
        target.write_text(original)
        os.utime(target, ns=(stamp.st_atime_ns, stamp.st_mtime_ns))
        if own_cache:
            shutil.rmtree(env["NUMBA_CACHE_DIR"], ignore_errors=True)
    return result


def markdown(results: list[dict]) -> str:
    """The kill table of docs/mutation_testing.md."""
    lines = ["| id | area | mutation | outcome | first failing test (reason) | wall s |",
             "|---|---|---|---|---|---|"]
    for r in results:
        first = r.get("failed") or [("", "")]
        name, reason = first[0]
        test = f"`{name.split('::', 1)[-1]}`" if name else ""
        kind, indep = NOT_INDEPENDENT.get(name.split("[")[0], (None, ()))
        if kind and r["area"] not in indep:
            test += f" ({kind})"
        if len(r.get("failed") or []) > 1:
            test += f" and {len(r['failed']) - 1} more"
        reason = reason.replace("|", "/")[:90]
        lines.append(f"| {r['id']} | {r['area']} | {r['what']} | {r['outcome']} | {test}"
                     f"{' — ' + reason if reason else ''} | {r.get('wall_s', '')} |")
    killed = sum(r["outcome"].startswith("killed") for r in results)
    indep = sum(r["outcome"] == "killed" for r in results)
    lines.append("")
    lines.append(f"{killed} of {len(results)} killed ({indep} by an independent check, "
                 f"{killed - indep} only by a twin, identity, recorded-value check or the time limit).")
    return "\n".join(lines)


def _terminate(signum, frame):
    raise SystemExit(128 + signum)


def main(argv=None) -> int:
    signal.signal(signal.SIGTERM, _terminate)
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ids", nargs="*", help="mutant ids (default: all)")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "flexcrane-mutants")
    ap.add_argument("--json", type=Path, default=None, help="append one result per line here")
    ap.add_argument("--per-test-timeout", type=float, default=300.0, help="s, pytest-timeout")
    ap.add_argument("--timeout", type=float, default=2400.0, help="s of wall time per mutant")
    ap.add_argument("--no-baseline", action="store_true", help="skip the run of the unmutated tests")
    ap.add_argument("--markdown", type=Path, default=None, help="print the table of a results file")
    ap.add_argument("--tests", nargs="+", default=None, help="test files instead of the areas'")
    ap.add_argument("--no-stop", action="store_true",
                    help="run every selected test (all failures listed; slower)")
    a = ap.parse_args(argv)
    if a.markdown:
        print(markdown([json.loads(x) for x in a.markdown.read_text().splitlines() if x.strip()]))
        return 0
    chosen = [m for m in MUTANTS if not a.ids or m.id in a.ids]
    unknown = set(a.ids) - {m.id for m in MUTANTS}
    if unknown:
        print(f"error: unknown mutant ids: {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    if a.list:
        for m in chosen:
            print(f"{m.id:5} {m.area:18} {m.path}: {m.what}")
        return 0
    a.work.mkdir(parents=True, exist_ok=True)
    sync(a.work)
    for m in chosen:  # every mutation must apply before any work
        n = (a.work / m.path).read_text().count(m.old)
        if n != m.count:
            print(f"error: {m.id}: its 'old' text occurs {n} times in {m.path} (expected {m.count})",
                  file=sys.stderr)
            return 2
    if not a.no_baseline:  # the unmutated tests must pass, or a 'kill' means nothing
        files = a.tests or sorted({f for m in chosen for f in TESTS[m.area]})
        env = dict(os.environ, PYTHONPATH=str(a.work), MPLBACKEND="Agg",
                   NUMBA_CACHE_DIR=str(a.work / ".numba_cache"))
        r = run_pytest(a.work, files, env, a.per_test_timeout, a.timeout * 3)
        print(f"baseline ({len(files)} files): exit {r['returncode']}, {r['wall_s']:.0f} s", flush=True)
        if r["returncode"] != 0:
            print(r["tail"], file=sys.stderr)
            return 1
    results = []
    for m in chosen:
        res = dict(id=m.id, area=m.area, path=m.path, what=m.what,
                   **run_mutant(m, a.work, a.per_test_timeout, a.timeout, a.tests, not a.no_stop))
        results.append(res)
        first = res.get("failed") or [("", "")]
        print(f"{m.id:5} {res['outcome']:20} {res.get('wall_s', '')!s:>7} s  {first[0][0]} "
              f"{first[0][1][:100]}", flush=True)
        if a.json:
            with a.json.open("a") as fh:
                fh.write(json.dumps(res) + "\n")
    print()
    print(markdown(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
