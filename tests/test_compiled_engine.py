"""The compiled Radau engine (``solver.engine: compiled``, docs/speed.md) against scipy's
``solve_ivp(method="Radau")`` on the same equations, and its parts against their numpy twins.

What these prove: the compiled integrator solves the reduced equations to its tolerance (two
implementations of the method, with different Jacobians and step sequences, agree to the
tolerance; at tight tolerances to ~1e-9), with the work of the same step controller (steps and
right-hand-side evaluations within a few per cent of scipy's, and of recorded reference runs:
an integrator that is accurate but wasteful fails here); the compiled drive and F_A resultants
are the numpy ones (bookkeeping: the same formulas written twice; the independent check of the
compiled F_A path is tests/test_augmented.py). The physics itself is verified by the rest of
the suite, which runs on the compiled engine by default.
"""
from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

from flexcrane_cli.config.reading import load_config
from flexcrane_cli.dynamics.equations import Drive, EquationsOfMotion
from flexcrane_cli.model.crane import build_model
from flexcrane_cli.dynamics.simulate import (SimulationError, jack_reaction_history, output_times_s,
                                    piston_motion, settings_from_config, simulate, simulate_batch)


#: Work of the compiled engine against scipy's Radau on the same problem (same method, same
#: step controller; only the Jacobian's difference steps differ): measured 0.97-1.003 for steps
#: and right-hand-side evaluations (all cases below, 2026-12-17); a controller with the wrong
#: exponent (-1/2 for -1/4) takes 1.09x the steps and 1.49x the evaluations.
WORK_RATIO_TO_SCIPY = (0.9, 1.05)


def _pair(model, st):
    a = simulate(model, st)
    b = simulate(model, replace(st, engine="scipy"))
    lo, hi = WORK_RATIO_TO_SCIPY
    for what, mine, theirs in (("steps", a.n_steps, b.n_steps), ("RHS", a.n_rhs, b.n_rhs)):
        assert lo * theirs <= mine <= hi * theirs, (what, mine, theirs)
    return a, b


@pytest.mark.parametrize("T, direction, load_kN", [(10.0, "up", 60.0), (10.0, "down", 40.0)])
def test_compiled_matches_scipy_radau_at_tight_tolerance(cfg, model, T, direction, load_kN):
    st = settings_from_config(cfg, motion_time_s=T, direction=direction, load_kN=load_kN,
                              rtol=1e-8, atol=1e-10)
    a, b = _pair(model, st)
    W = load_kN * 1e3
    assert np.abs(a.F_A_N - b.F_A_N).max() < 1e-7 * W
    assert np.abs(a.piston_force_N - b.piston_force_N).max() < 1e-7 * np.abs(b.piston_force_N).max()
    assert np.abs(a.eta - b.eta).max() < 1e-7 * np.abs(b.eta).max()
    assert np.abs(a.swing_rad - b.swing_rad).max() < 1e-8


@pytest.mark.parametrize("case", ["second_order", "linear", "rigid", "trapezoidal_to_radius",
                                  "demo_crane"])
def test_compiled_matches_scipy_radau_at_default_tolerance(cfg, model, case):
    load_kN = 50.0
    kw = {}
    c = cfg
    if case == "second_order":  # the shipped crane, the reference run of the work counts below
        load_kN = 60.0
    elif case == "linear":
        c = cfg.model_copy(update={"boom": cfg.boom.model_copy(update={"theory": "linear"})})
        model = build_model(c)
    elif case == "rigid":
        c, model = cfg, build_model(cfg, rigid=True)
    elif case == "trapezoidal_to_radius":  # a stop at 10 m and a 5 s dwell at rest
        c = cfg.model_copy(update={"motion": cfg.motion.model_copy(update={"profile": "trapezoidal"})})
        model = build_model(c)
        kw = dict(motion_kind="to_radius", direction="down",
                  theta_chart_rad=float(model.geometry.theta_at_radius(10.0)), dwell_s=5.0)
    else:
        from pathlib import Path

        c = load_config(Path(__file__).resolve().parents[1] / "configs" / "demo_rear_pull.yaml")
        model = build_model(c)
        load_kN = 20.0
    st = settings_from_config(c, motion_time_s=10.0, load_kN=load_kN, **kw)
    a, b = _pair(model, st)
    # both integrators hold their error to rtol: their F_A differ by a few rtol x W (measured
    # 2026-12-17, max over these cases: 3.7e-6 W at rtol 1e-5, 6.7e-5 W at the default 1e-4,
    # the demo crane), far below the 0.1 kN of load the chart resolves
    assert np.abs(a.F_A_N - b.F_A_N).max() < 2 * st.rtol * load_kN * 1e3
    assert a.n_rhs > 0 and a.n_steps > 0


#: Reference runs of the compiled engine (shipped crane, second-order boom, default rtol 1e-4
#: unless given) and their work: (accepted steps, right-hand-side evaluations including the
#: Jacobians'), measured 2026-12-17 (2-core x86_64 sandbox, shared; the counts do not depend
#: on the machine's speed). An intended change of the integrator re-records them; so did issue
#: 22's default rtol 1e-4 (at the former 1e-5: 829 / 9052, 755 / 7286, 1595 / 13691, 101 / 793).
REFERENCE_WORK = {
    "10 s up, 60 kN": (dict(motion_time_s=10.0, direction="up", load_kN=60.0), False, 488, 5820),
    "10 s down, 40 kN": (dict(motion_time_s=10.0, direction="down", load_kN=40.0), False, 523, 5287),
    "30 s up, 60 kN": (dict(motion_time_s=30.0, direction="up", load_kN=60.0), False, 974, 9131),
    "10 s up, 60 kN, rtol 1e-9": (dict(motion_time_s=10.0, direction="up", load_kN=60.0,
                                       rtol=1e-9, atol=1e-11), False, 7988, 71237),
    "rigid, 10 s up, 60 kN": (dict(motion_time_s=10.0, direction="up", load_kN=60.0), True, 70, 549),
}


@pytest.mark.parametrize("name", list(REFERENCE_WORK))
def test_reference_runs_do_their_recorded_work(cfg, model, name):
    """Steps and evaluations within 10 % of the recorded ones: a step controller that is still
    accurate but works more (or a cheaper one that is no longer accurate, also caught by the
    accuracy tests) fails here."""
    kw, rigid, steps, n_rhs = REFERENCE_WORK[name]
    res = simulate(model.as_rigid() if rigid else model, settings_from_config(cfg, **kw))
    assert abs(res.n_steps / steps - 1) < 0.1, (res.n_steps, steps)
    assert abs(res.n_rhs / n_rhs - 1) < 0.1, (res.n_rhs, n_rhs)


def test_batch_rows_are_independent(cfg, model):
    """Every hook load is integrated on its own steps: a load's result does not depend on
    the batch it is in (bit for bit)."""
    st = settings_from_config(cfg, motion_time_s=10.0, direction="up")
    _, _, alone = simulate_batch(model, st, [55.0], jack_only=True)
    _, _, batch = simulate_batch(model, st, [20.0, 55.0, 140.0], jack_only=True)
    assert np.array_equal(alone[0], batch[1])


def test_compiled_resultants_match_the_numpy_jack_reaction(cfg, model):
    """F_A from the compiled mass-point resultants = :func:`jack_reaction_history` (numpy)
    on the same states (bookkeeping: the same mass points; catches a dropped body or term)."""
    st = settings_from_config(cfg, motion_time_s=10.0, direction="down")
    t, th, FA = simulate_batch(model, st, [35.0, 90.0], jack_only=True)
    _, _, FA_np = simulate_batch(model, replace(st, engine="scipy"), [35.0, 90.0], jack_only=True)
    # same physics, different integrators: agree to the integration tolerance
    assert np.abs(FA - FA_np).max() < 2e-5 * 90e3
    # the same states through both post-processors: agree to round-off
    from flexcrane_cli.dynamics.simulate import _integrate, _resultant_moments
    from flexcrane_cli.dynamics.equations import static_equilibrium

    mot, th0, _ = piston_motion(model, st)
    m = np.array([35.0, 90.0]) * 1e3 / model.gravity
    eom = EquationsOfMotion(model, Drive(model, mot, th0), m)
    n = model.boom.n_modes
    x0 = np.zeros((2, 2 * (n + 1)))
    x0[:, :n] = static_equilibrium(model, th0, m)
    t_out = output_times_s(model, st)
    xs = _integrate(eom, x0.ravel(), mot.breakpoints(), t_out, st, "test").reshape(len(t_out), 2, -1)
    H, _ = _resultant_moments(model, eom, t_out, xs, m)
    geo = model.geometry
    FA_c = (model.chassis_weight_N * geo.arm_chassis_m - H[:, 0]) / geo.arm_jacks_m
    for j in range(2):
        FA_j = jack_reaction_history(model, eom, t_out, xs[:, j], m[j])
        assert np.abs(FA_c[j] - FA_j).max() < 1e-9 * model.chassis_weight_N


def test_compiled_sector_moments_match_numpy(cfg, model):
    st = settings_from_config(cfg, motion_time_s=10.0, direction="up")
    P = np.array([[2.0, 0.3], [-1.5, 0.1]])
    _, _, Mc = simulate_batch(model, st, [40.0], chassis_moments_about=P)
    _, _, Ms = simulate_batch(model, replace(st, engine="scipy"), [40.0], chassis_moments_about=P)
    assert Mc.shape == Ms.shape == (1, 2, len(output_times_s(model, st)))
    assert np.abs(Mc - Ms).max() < 2e-5 * np.abs(Ms).max()


def test_compiled_drive_matches_the_vectorised_drive(cfg):
    """drive_at (compiled) against Drive.boom + Drive.rope (numpy, vectorised formulas),
    both profiles, over the motion and a dwell after it."""
    from flexcrane_cli.dynamics.compiled import drive_at, drive_parameters

    for profile in ("cycloidal", "trapezoidal"):
        c = cfg.model_copy(update={"motion": cfg.motion.model_copy(update={"profile": profile})})
        model = build_model(c, rigid=True)
        st = settings_from_config(c, motion_time_s=10.0, direction="down", motion_kind="to_radius",
                                  theta_chart_rad=float(model.geometry.theta_at_radius(9.0)),
                                  dwell_s=3.0)
        mot, th0, _ = piston_motion(model, st)
        drive = Drive(model, mot, th0)
        dp = drive_parameters(drive)
        T = mot.end_time_s
        t = np.concatenate([np.linspace(0.013, T - 1e-3, 301), [mot.motion_time_s + 0.5]])
        ref = np.array([*drive.boom(t)])
        ref = np.vstack([ref, np.array(drive.rope(*ref))])
        got = np.array([drive_at(float(ti), dp) for ti in t]).T
        scale = np.abs(ref).max(1, keepdims=True) + 1e-300
        assert np.abs(got - ref).max() / 1.0 < 1e-9 * scale.max()
        assert np.allclose(got, ref, rtol=1e-9, atol=1e-9 * scale.max())
        # the scalar fast path of the scipy engine agrees too (dwell: at rest)
        at = np.array([drive.at(float(ti)) for ti in t]).T
        assert np.allclose(at, ref, rtol=1e-9, atol=1e-9 * scale.max())


def test_halving_the_tolerances_changes_little_and_costs_the_predicted_steps(cfg, model):
    """The convergence criterion of the speed work, with bounds near what is measured (T = 10 s
    up, 32.4 kN, 2026-12-17, the default rtol 1e-4 of issue 22): halving rtol and atol moves
    the peak piston force by < 1e-6 (measured 1.2e-7), min F_A by < 2e-4 of itself (7.4e-5)
    and F_A anywhere by < 5e-5 of the load's weight (2.0e-5). These bounds are 10x, 4x and 5x
    the former ones (1e-7, 5e-5, 1e-5 at rtol 1e-5, measured 8e-9, 1.5e-5, 2.5e-6): the
    default is 10x looser; what it does to the chart is decided by the convergence study of
    the whole chart (docs/numerics.md). And the tighter run works more, as the step
    controller predicts: Radau IIA's embedded error estimate is O(h⁴), so h ∝ tol^(1/4) and
    the steps grow by 2^(1/4) = 1.19 (measured 1.22; ÷10: 1.78, measured 1.89; ÷100: 3.16,
    measured 3.39). An engine deaf to rtol/atol (the "tight" run is the same run) fails here."""
    st = settings_from_config(cfg, motion_time_s=10.0, direction="up", load_kN=32.4)
    a = simulate(model, st)
    b = simulate(model, replace(st, rtol=st.rtol / 2, atol=st.atol / 2))
    assert abs(a.piston_force_N.max() / b.piston_force_N.max() - 1) < 1e-6
    assert abs(a.F_A_N.min() - b.F_A_N.min()) < 2e-4 * abs(b.F_A_N.min())
    assert np.abs(a.F_A_N - b.F_A_N).max() < 5e-5 * 32.4e3
    assert 1.1 < b.n_steps / a.n_steps < 1.35, (a.n_steps, b.n_steps)
    assert b.n_rhs > 1.1 * a.n_rhs, (a.n_rhs, b.n_rhs)


def test_failed_integration_is_a_simulation_error(cfg, model, monkeypatch):
    """A row that cannot be integrated (here: a non-finite start) ends in one SimulationError
    naming the run and what to try, never in a silent result."""
    import flexcrane_cli.dynamics.simulate as sim

    real = sim.static_equilibrium
    monkeypatch.setattr(sim, "static_equilibrium", lambda *a: real(*a) * np.nan)
    st = settings_from_config(cfg, motion_time_s=10.0, direction="up")
    with pytest.raises(SimulationError, match="integration failed.*non-finite.*solver.engine: scipy") as err:
        simulate_batch(model, st, [40.0], jack_only=True)
    msg = str(err.value)
    assert "40 kN" in msg and "T = 10 s" in msg and "t = 0.000 s" in msg and "theta = " in msg


@pytest.mark.parametrize("engine", ["compiled", "scipy"])
def test_max_steps_ends_a_runaway_run_with_one_clear_error(cfg, model, engine):
    """solver.max_steps stops a run after that many steps (compiled: accepted and rejected, a
    loop of rejections included; scipy: accepted) with one SimulationError naming the run,
    where it stopped, the steps and what to try. Here the limit is set below the 488 + 55
    steps the 10 s run needs; the default is far above any real run (the rtol 1e-9 reference
    run needs < 1 % of it)."""
    st = settings_from_config(cfg, motion_time_s=10.0, direction="up", load_kN=60.0,
                              engine=engine, max_steps=300)
    with pytest.raises(SimulationError) as err:
        simulate_batch(model, st, [60.0, 80.0], jack_only=True)
    msg = str(err.value)
    assert "\n" not in msg
    assert "batch of 2 loads 60-80 kN" in msg and "T = 10 s" in msg and "up" in msg
    steps = r"300 steps \(\d+ rejected\)" if engine == "compiled" else "300 accepted steps"
    assert re.search(steps + " reached solver.max_steps = 300,", msg) and "of 10 s" in msg
    assert "raise solver.max_steps" in msg and "solver.engine: scipy" in msg
    t_stop = float(msg.split("at t = ")[1].split(" s")[0])
    assert 0.5 < t_stop < 5.0  # 300 of the 488 + 55 steps: before the motion's end
    assert cfg.solver.max_steps > 100 * REFERENCE_WORK["10 s up, 60 kN, rtol 1e-9"][2]
    # the same run within its limit
    simulate_batch(model, replace(st, max_steps=1000), [60.0], jack_only=True)


def test_division_by_zero_in_the_compiled_equations_is_a_simulation_error(cfg, model):
    """Compiled code raises ZeroDivisionError where numpy would give inf (here a weightless
    hook load: the swing equation's mass m_L ℓ² is zero): it ends in one SimulationError, not
    in a traceback."""
    from flexcrane_cli.dynamics.simulate import _integrate

    st = settings_from_config(cfg, motion_time_s=10.0)
    mot, th0, _ = piston_motion(model, st)
    eom = EquationsOfMotion(model, Drive(model, mot, th0), np.array([0.0]))
    x0 = np.zeros(2 * (model.boom.n_modes + 1))
    with pytest.raises(SimulationError, match=r"^integration failed \(weightless\): division by "
                                              r"zero .*solver.engine: scipy$"):
        _integrate(eom, x0, mot.breakpoints(), output_times_s(model, st), st, "weightless")
