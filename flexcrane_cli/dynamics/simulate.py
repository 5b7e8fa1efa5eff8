"""``simulate()``: one luffing motion of the crane with a hook load -> a time-history result.

The front function of the solver (docs/model.md §4–§6): builds the prescribed drive, starts from
static equilibrium, integrates the reduced equations (:mod:`~flexcrane_cli.dynamics.equations`) with a variable-step
scipy method, restarting at the profile's breakpoints, and recovers the constraint forces,
F_A and the energy terms at the output steps (:mod:`forces`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .equations import Drive, EquationsOfMotion, static_equilibrium, static_swing_rad
from .forces import (jack_front_eq21_mirror, jack_rear_dalembert, jack_rear_eq21,
                     jack_rear_from_invariants, joint_forces, moving_masses)
from ..geometry.linkage import rot
from .modal import buckling_ratio_history
from ..model.crane import CraneModel
from ..model.load_cases import GUST_RISE_S
from .motion import PistonMotion, luffing_motion, operator_motion

KN = 1000.0

#: Output-grid resolution (docs/robustness.md, the output grid): tipping is searched on the output steps, so
#: the step is the finest of solver.output_step_s, the motion time / MIN_STEPS_PER_MOTION, a
#: ramp / STEPS_PER_RAMP and the period of the boom's lowest mode / STEPS_PER_PERIOD.
MIN_STEPS_PER_MOTION = 200
STEPS_PER_RAMP = 10
STEPS_PER_PERIOD = 10
#: Resource bounds checked before any work: output steps of one run, and the states held at
#: once by a batched integration (larger batches are split; 8 bytes each).
MAX_OUTPUT_STEPS = 200_000
MAX_BATCH_STATE_VALUES = 20_000_000


class SimulationError(RuntimeError):
    """A numerical failure, with what was being simulated and where it failed."""


def output_step_s(model: CraneModel, settings: "RunSettings") -> float:
    """The output step of a run: fine enough to resolve the motion and the boom's lowest mode
    (an upper bound is solver.output_step_s; see the constants above)."""
    T = settings.motion_time_s
    ramp = settings.ramp_s if settings.ramp_s is not None else T
    dt = min(settings.output_step_s, T / MIN_STEPS_PER_MOTION, ramp / STEPS_PER_RAMP)
    if model.boom.n_modes:
        f_low = float(np.min(model.boom.modes.frequency_Hz))
        if f_low > 0 and math.isfinite(f_low):
            dt = min(dt, 1.0 / (STEPS_PER_PERIOD * f_low))
    return dt


def output_times_s(model: CraneModel, settings: "RunSettings", key: str = "motion time") -> np.ndarray:
    """The output grid 0..T of a run (:func:`output_step_s`); a grid beyond MAX_OUTPUT_STEPS is
    refused before any work as a ConfigError naming ``key`` (the option or config key of T)."""
    from ..config.messages import ConfigError

    T = settings.motion_time_s
    if settings.motion_kind != "full":  # an operator motion: its own duration, dwell included
        T = piston_motion(model, settings)[0].end_time_s
    dt = output_step_s(model, settings)
    steps = T / dt if dt > 0 else math.inf
    if not (math.isfinite(steps) and steps <= MAX_OUTPUT_STEPS):
        f = (f", the boom's lowest mode {float(np.min(model.boom.modes.frequency_Hz)):.3g} Hz"
             if model.boom.n_modes else "")
        from dataclasses import replace

        coarsest = output_step_s(model, replace(settings, output_step_s=math.inf))
        fix = (f"solver.output_step_s of at least {T / MAX_OUTPUT_STEPS:.3g} s"
               if T / coarsest <= MAX_OUTPUT_STEPS else "a shorter motion time")
        raise ConfigError([f"{key}: {T:g}: needs {steps:.3g} output steps of {dt:.3g} s "
                           f"(solver.output_step_s = {settings.output_step_s:g} s, ramps of "
                           f"{settings.ramp_s:g} s{f}); at most {MAX_OUTPUT_STEPS} per run: use "
                           f"{fix}"])
    nt = int(math.ceil(steps - 1e-9)) + 1
    return np.linspace(0.0, T, nt)


@dataclass(frozen=True)
class RunSettings:
    """What to simulate: motion time, hook load, direction and solver settings."""

    motion_time_s: float
    load_kN: float
    direction: str = "up"
    ramp_s: float | None = None  # None: the config's ramp rule
    profile: str = "cycloidal"
    rtol: float = 1e-6
    atol: float = 1e-9
    output_step_s: float = 0.01
    method: str = "Radau"
    engine: str = "compiled"  # Radau: "compiled" (module compiled) or "scipy" (solve_ivp)
    max_drift_m: float = 1e-8
    max_steps: int = 1_000_000  # solver.max_steps: steps per run, a runaway guard
    max_swing_deg: float = 10.0  # validity of the rigid-rope, small-swing model
    max_tip_deflection_fraction: float = 0.02
    max_buckling_ratio: float = 0.3  # axial force state / critical (1/λ_cr)
    # operator motions (motion.operator_motion, docs/operator_motions.md); "full": the paper's
    motion_kind: str = "full"
    theta_chart_rad: float | None = None  # chart angle θ_R where the motion starts or stops
    stop_ramp_s: float | None = None  # lmi_stop: deceleration ramp of the cut-off
    dwell_s: float = 0.0  # to_radius, lmi_stop: time at rest after the stop
    # the wind of the config (docs/load_cases.md §1): a (1 − cos) gust from still air rising
    # over this time as the motion starts (the dynamic curves); 0: steady from the start
    gust_rise_s: float = GUST_RISE_S

    def label(self) -> str:
        what = self.direction if self.motion_kind == "full" else (
            f"{self.motion_kind} at theta = {math.degrees(self.theta_chart_rad):.2f} deg")
        return f"load {self.load_kN:g} kN, T = {self.motion_time_s:g} s, {what}"


def settings_from_config(cfg, **overrides) -> RunSettings:
    """Run settings with the config's defaults (ramp rule, profile, tolerances)."""
    T = overrides.pop("motion_time_s", cfg.motion.times_s[0])
    base = dict(motion_time_s=T, load_kN=cfg.motion.hook_load_kN, direction="up",
                ramp_s=cfg.ramp_s(T), profile=cfg.motion.profile, rtol=cfg.solver.rtol,
                atol=cfg.solver.atol, output_step_s=cfg.solver.output_step_s,
                method=cfg.solver.method, engine=cfg.solver.engine,
                max_drift_m=cfg.solver.max_drift_m, max_steps=cfg.solver.max_steps,
                max_swing_deg=cfg.validity.max_swing_deg,
                max_tip_deflection_fraction=cfg.validity.max_tip_deflection_fraction,
                max_buckling_ratio=cfg.validity.max_buckling_ratio)
    op = getattr(cfg, "operator_motions", None)
    if op is not None:
        base.update(stop_ramp_s=op.lmi_stop_ramp_s, dwell_s=op.dwell_s)
    if overrides.get("ramp_s") is None:
        overrides.pop("ramp_s", None)
    base.update(overrides)
    return RunSettings(**base)


def piston_motion(model: CraneModel, settings: RunSettings) -> tuple[PistonMotion, float, float]:
    """The prescribed stroke motion of a run and its start and end boom angles."""
    if settings.ramp_s is None:
        raise ValueError("RunSettings.ramp_s is not set: use settings_from_config (the config's ramp rule)")
    if settings.motion_kind != "full":
        return operator_motion(model.geometry, model.theta_range_rad, settings.motion_kind,
                               settings.theta_chart_rad, settings.profile, settings.motion_time_s,
                               settings.ramp_s, settings.stop_ramp_s, settings.dwell_s)
    return luffing_motion(model.geometry, model.theta_range_rad, settings.direction,
                          settings.profile, settings.motion_time_s, settings.ramp_s)


@dataclass
class SimulationResult:
    """Time history of one run; :meth:`to_dataframe` gives the table of ``history.csv``."""

    settings: RunSettings
    model_name: str
    rigid: bool
    t: np.ndarray
    theta: np.ndarray
    radius_m: np.ndarray
    piston_force_N: np.ndarray
    F_A_N: np.ndarray
    F_A_dalembert_N: np.ndarray
    F_A0_N: np.ndarray  # (nt, 2) boom + bracket on the chassis
    F_B0_N: np.ndarray  # (nt, 2) cylinder on the chassis
    node_deflection_m: np.ndarray  # (nt, n_nodes) transverse, in n¹
    swing_rad: np.ndarray
    rope_tension_N: np.ndarray
    rope_length_m: np.ndarray
    eta: np.ndarray
    energy: dict = field(default_factory=dict)
    drift_m: float = 0.0
    n_rhs: int = 0
    n_steps: int = 0
    warnings: list = field(default_factory=list)
    flags: dict = field(default_factory=dict)
    node_stations_m: np.ndarray | None = None  # s of the mesh nodes (model.boom.fe.s_nodes)
    buckling_ratio: np.ndarray | None = None  # 1/λ_cr of the current axial force state
    theory: str = "linear"
    F_B_N: np.ndarray | None = None  # front-jack reaction (eq. 21 mirrored about the rear jack)

    @property
    def theta_deg(self):
        return np.degrees(self.theta)

    def validity_flags(self, boom_length_m: float) -> dict[str, np.ndarray]:
        buckling = (self.buckling_ratio if self.buckling_ratio is not None
                    else np.zeros_like(self.t)) > self.settings.max_buckling_ratio
        return validity_flags(self.settings, boom_length_m, self.rope_tension_N, self.swing_rad,
                              self.node_deflection_m[:, -1], buckling, self.F_B_N)

    def to_dataframe(self, node_stations_m=None):
        """The history table (:meth:`columns` as a DataFrame)."""
        import pandas as pd

        return pd.DataFrame(self.columns(node_stations_m))

    def columns(self, node_stations_m=None) -> dict[str, np.ndarray]:
        """The history table's columns in order (name → array over the output steps);
        deflection columns are named by node and station (``defl_node13_s19.50m_m``,
        :func:`~flexcrane_cli.geometry.stations.deflection_column`), ``node_stations_m`` being
        the mesh nodes' s (default: the run's own ``model.boom.fe.s_nodes``)."""
        if node_stations_m is None:
            node_stations_m = self.node_stations_m

        from ..geometry.stations import deflection_column

        cols = {
            "t_s": self.t, "theta_deg": self.theta_deg, "radius_m": self.radius_m,
            "piston_force_N": self.piston_force_N, "F_A_N": self.F_A_N,
            "F_A_dalembert_N": self.F_A_dalembert_N,
            **({"F_B_N": self.F_B_N} if self.F_B_N is not None else {}),
            "F_A0x_N": self.F_A0_N[:, 0], "F_A0y_N": self.F_A0_N[:, 1],
            "F_B0x_N": self.F_B0_N[:, 0], "F_B0y_N": self.F_B0_N[:, 1],
        }
        if len(node_stations_m) != self.node_deflection_m.shape[1]:
            raise ValueError(f"{len(node_stations_m)} node stations for "
                             f"{self.node_deflection_m.shape[1]} nodes")
        for j, s in enumerate(node_stations_m):
            cols[deflection_column(j + 1, float(s))] = self.node_deflection_m[:, j]
        cols["swing_deg"] = np.degrees(self.swing_rad)
        cols["rope_tension_N"] = self.rope_tension_N
        cols["rope_length_m"] = self.rope_length_m
        if self.buckling_ratio is not None:
            cols["buckling_ratio"] = self.buckling_ratio
        for k in range(self.eta.shape[1]):
            cols[f"eta{k + 1}"] = self.eta[:, k]
        for name, flag in self.flags.items():
            cols[f"flag_{name}"] = flag
        return cols


def validity_flags(settings: RunSettings, boom_length_m: float, rope_tension_N, swing_rad,
                   tip_deflection_m, buckling, F_B_N=None) -> dict[str, np.ndarray]:
    """The model-validity flags per output step (docs/model.md §7): slack rope, swing, tip
    deflection, ``buckling`` (the steps above ``settings.max_buckling_ratio``) and, given the
    front-jack reaction F_B (docs/standing.md), ``rear_tipping`` where F_B ≤ 0. (The chart's
    validity runs leave F_B out: the unloaded run of each curve bounds the backward tipping of
    every load, :mod:`~flexcrane_cli.charts.standing`.)"""
    s = settings
    out = dict(slack_rope=np.asarray(rope_tension_N) <= 0.0,
               large_swing=np.abs(np.degrees(swing_rad)) > s.max_swing_deg,
               large_deflection=np.abs(tip_deflection_m) > s.max_tip_deflection_fraction * boom_length_m,
               buckling=np.asarray(buckling, bool))
    if F_B_N is not None:
        out["rear_tipping"] = np.asarray(F_B_N) <= 0.0
    return out


@dataclass
class RunValidity:
    """The validity flags of one run without the rest of its history (``simulate_batch(...,
    validity_only=True)``): the output steps, θ(t) and the flags of :func:`validity_flags`."""

    settings: RunSettings
    t: np.ndarray
    theta: np.ndarray
    flags: dict

def simulate(model: CraneModel, settings: RunSettings) -> SimulationResult:
    """Simulate one motion (docs/model.md §4, §5) and recover forces and F_A (§6)."""
    return simulate_batch(model, settings, [settings.load_kN])[0]


def simulate_batch(model: CraneModel, settings: RunSettings, loads_kN, jack_only: bool = False,
                   chassis_moments_about=None, validity_only: bool = False,
                   witness: bool = False):
    """The same motion for several hook loads, integrated together as one system.

    The loads share the prescribed drive; their equations are independent, so the batched
    Jacobian is block diagonal. One result per load (``settings.load_kN`` is replaced); with
    ``jack_only`` just (t, θ(t), F_A (n_loads, nt)) from the invariant mass integrals, with
    ``witness`` also one :class:`~.witness.RunWitness` per load (t, θ, F_A, witnesses: what the
    validity flags of each run need, docs/speed.md); with ``validity_only`` one
    :class:`RunValidity` per load (the flags of the full result, the constraint-drift check
    included, without its forces and energies).
    """
    from dataclasses import replace

    loads_kN = [float(w) for w in loads_kN]
    for w in loads_kN:
        if not (w > 0 and math.isfinite(w)):
            raise SimulationError(f"hook load must be a positive number of kN, got {w}")
    t_out = output_times_s(model, settings)
    k = 2 * (model.boom.n_modes + 1)
    per_batch = max(1, MAX_BATCH_STATE_VALUES // (len(t_out) * k))
    if len(loads_kN) > per_batch:  # bounded memory: split the batch
        parts = [simulate_batch(model, settings, loads_kN[i:i + per_batch], jack_only,
                                chassis_moments_about, validity_only, witness)
                 for i in range(0, len(loads_kN), per_batch)]
        if jack_only and witness:
            return (parts[0][0], parts[0][1], np.concatenate([p[2] for p in parts]),
                    [w for p in parts for w in p[3]])
        if jack_only or chassis_moments_about is not None:
            return parts[0][0], parts[0][1], np.concatenate([p[2] for p in parts])
        return [r for p in parts for r in p]
    mot, th0, _ = piston_motion(model, settings)
    drive = Drive(model, mot, th0, settings.gust_rise_s if model.load_case.has_wind else 0.0)
    m_load = np.array(loads_kN) * KN / model.gravity
    eom = EquationsOfMotion(model, drive, m_load if len(m_load) > 1 else m_load[0])
    n = model.boom.n_modes
    k = 2 * (n + 1)
    x0 = np.zeros((len(m_load), k))
    w0 = float(drive.wind_factor(0.0)) if model.load_case.has_wind else 0.0
    x0[:, :n] = static_equilibrium(model, th0, m_load, w0)  # w0: the wind at t = 0
    if model.load_case.tilt_rad or w0:  # the rope along the load's weight and drag at rest
        x0[:, n] = static_swing_rad(model, m_load, w0)
    nt = len(t_out)
    if len(loads_kN) == 1:
        what = replace(settings, load_kN=loads_kN[0]).label()
    else:
        what = (f"batch of {len(loads_kN)} loads {min(loads_kN):g}-{max(loads_kN):g} kN, "
                f"{replace(settings, load_kN=0.0).label().split(', ', 1)[1]}")
    xs = _integrate(eom, x0.ravel(), mot.breakpoints(), t_out, settings, what)
    xs = xs.reshape(nt, len(m_load), k)
    # the drive is the same for every load: evaluate it once at the output steps
    th, thd, thdd = drive.boom(t_out)
    kin = (th, thd, thdd, *drive.rope(th, thd, thdd))
    compiled = settings.method == "Radau" and settings.engine == "compiled"
    if compiled and (jack_only or chassis_moments_about is not None):
        H, wit = _resultant_moments(model, eom, t_out, xs, m_load, chassis_moments_about)
        if chassis_moments_about is None:  # d'Alembert about the tipping edge (eq. 21)
            geo = model.geometry
            FA = (model.chassis_moment_Nm - H[:, 0]) / geo.arm_jacks_m
            _check_finite(model, t_out, th, FA, what)
            if witness:
                from .witness import witnesses

                _check_drift(model, settings, eom, t_out, th)
                _check_finite(model, t_out, th, np.transpose(wit, (0, 2, 1)).reshape(-1, len(t_out)),
                              what)
                return t_out, th, FA, witnesses(model, settings, th, thd, wit)
            return t_out, th, FA
        M = -H
        _check_finite(model, t_out, th, M.reshape(-1, len(t_out)), what)
        return t_out, th, M
    if chassis_moments_about is not None:  # slewing sectors: (t, θ, M (n_loads, n_points, nt))
        M = np.array([chassis_moment_history(model, eom, t_out, xs[:, j], m_load[j],
                                             chassis_moments_about, kin) for j in range(len(m_load))])
        _check_finite(model, t_out, th, M.reshape(-1, len(t_out)), what)  # F_A follows from M
        return t_out, th, M
    if validity_only:
        return [run_validity(model, replace(settings, load_kN=w), eom, t_out, xs[:, j], m_load[j], kin)
                for j, w in enumerate(loads_kN)]
    if jack_only:
        FA = np.array([jack_reaction_history(model, eom, t_out, xs[:, j], m_load[j], kin)
                       for j in range(len(m_load))])
        _check_finite(model, t_out, th, FA, what)
        if witness:  # the scipy engine: the witnesses of the flags of run_validity
            from .witness import from_flags

            return t_out, th, FA, [from_flags(run_validity(
                model, replace(settings, load_kN=w), eom, t_out, xs[:, j], m_load[j], kin))
                for j, w in enumerate(loads_kN)]
        return t_out, th, FA
    res = [postprocess(model, replace(settings, load_kN=w), eom, t_out, xs[:, j], m_load[j], kin)
           for j, w in enumerate(loads_kN)]
    _check_finite(model, t_out, th, np.array([r.F_A_N for r in res]), what)
    return res


def _resultant_moments(model: CraneModel, eom: EquationsOfMotion, t, xs, load_mass,
                       points_m=None) -> np.ndarray:
    """Moment H_P of all inertia and weight forces about each point P, (n_loads, n_points, nt),
    and the witness quantities of :func:`~.compiled_resultants.load_resultants` (n_loads, nt, 4):
    the compiled twin of :func:`jack_reaction_history` / :func:`chassis_moment_history`
    (the same mass points; H_P = H_O − P × F). Default P: the tipping edge (front jacks)."""
    from .compiled import (cloud_invariants, drive_parameters, geometry_parameters,
                           sparse_operator, work_size)
    from .compiled_resultants import load_resultants

    b = model.boom
    n = b.n_modes
    op = eom.polynomial_operator()
    ptr, col, val, row, ia, ib, ic = _sparse(model, op, sparse_operator)
    cache = b.__dict__.setdefault("_operator_cache", {})
    lam = model.load_case.boom_width_area_m2
    key = ("cloud_invariants", None if lam is None else np.asarray(lam, float).tobytes())
    if key not in cache:
        cache[key] = cloud_invariants(b, lam)
    wit = np.empty(np.shape(xs)[:2] + (4,))
    tip_y = np.ascontiguousarray(b.phi_nodes_y[-1], float) if n else np.zeros(0)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        R = load_resultants(np.ascontiguousarray(xs, float), np.asarray(t, float),
                            np.asarray(load_mass, float), drive_parameters(eom.drive), ptr, col,
                            val, row, ia, ib, ic, np.ascontiguousarray(b.phi_tip, float), n,
                            float(model.gravity), np.empty(work_size(op, n)),
                            geometry_parameters(model), cache[key], tip_y, wit)
    P = (np.atleast_2d(np.asarray(points_m, float)) if points_m is not None
         else np.atleast_2d(np.asarray(model.geometry.jack_front, float)))
    F, H_O = R[..., :2], R[..., 2]  # (nt, loads, 2), (nt, loads)
    H = H_O[None] - (P[:, 0, None, None] * F[None, ..., 1] - P[:, 1, None, None] * F[None, ..., 0])
    return np.transpose(H, (2, 0, 1)), np.transpose(wit, (1, 0, 2))  # (loads, points, nt), (loads, nt, 4)


def _sparse(model: CraneModel, op, sparse_operator):
    """The compiled engine's CSR form of the boom's operator, built once per operator."""
    cache = model.boom.__dict__.setdefault("_operator_cache", {})
    key = ("sparse", id(op))
    if key not in cache or cache[key][0] is not op:
        cache[key] = (op, sparse_operator(op))
    return cache[key][1]


def simulate_rows(model: CraneModel, rows, jack_only: bool = False, validity_only: bool = False,
                  witness: bool = False):
    """Runs of different settings, one hook load each (``settings.load_kN``), in the order of
    ``rows``: the rows that share a motion are integrated together (:func:`simulate_batch`;
    the compiled engine integrates every row on its own steps, so a row's result does not
    depend on the others). Per row: a :class:`SimulationResult`, with ``jack_only`` the
    tuple (t, θ(t), F_A(t)) (with ``witness`` also the run's :class:`~.witness.RunWitness`),
    with ``validity_only`` a :class:`RunValidity`."""
    from dataclasses import replace

    groups: dict = {}
    for i, st in enumerate(rows):
        groups.setdefault(replace(st, load_kN=1.0), []).append(i)
    out = [None] * len(rows)
    for st, idx in groups.items():
        res = simulate_batch(model, st, [rows[i].load_kN for i in idx], jack_only=jack_only,
                             validity_only=validity_only, witness=witness and jack_only)
        for k, i in enumerate(idx):
            if jack_only:
                out[i] = (res[0], res[1], res[2][k]) + ((res[3][k],) if witness else ())
            else:
                out[i] = res[k]
    return out


def _check_finite(model: CraneModel, t, theta, F_A, what: str) -> None:
    """Non-finite jack reactions are a numerical failure, never 'stable' (F_A = inf > 0)."""
    bad = ~np.isfinite(F_A)
    if not bad.any():
        return
    i = int(np.argmax(bad.any(axis=0)))
    weights = {"chassis.weight_N": model.chassis_weight_N * model.geometry.arm_chassis_m,
               "boom.density_kg_m3": model.boom.mass_kg, "gravity_m_s2": model.gravity}
    culprit = next((k for k, v in weights.items() if not np.isfinite(v) or abs(v) > 1e150), None)
    hint = (f"; {culprit} is out of range" if culprit else
            "; try a smaller solver.rtol or check the crane's data")
    raise SimulationError(f"non-finite jack reaction F_A ({what}) at t = {t[i]:.3f} s, theta = "
                          f"{math.degrees(float(theta[i])):.2f} deg{hint}")


def _integrate(eom: EquationsOfMotion, x0, breakpoints, t_out, settings: RunSettings, what: str):
    """Integrate segment by segment between the profile's breakpoints; states at t_out.

    ``solver.engine = compiled`` with ``solver.method = Radau``: the compiled Radau IIA
    (:mod:`compiled`), every hook load on its own steps; otherwise scipy's solve_ivp."""
    if settings.method == "Radau" and settings.engine == "compiled":
        return _integrate_compiled(eom, x0, breakpoints, t_out, settings, what)
    return _integrate_scipy(eom, x0, breakpoints, t_out, settings, what)


def _integrate_compiled(eom: EquationsOfMotion, x0, breakpoints, t_out, settings: RunSettings,
                        what: str):
    """:func:`_integrate` with the compiled Radau IIA (docs/speed.md)."""
    try:
        from .compiled import (OK, TOO_MANY_STEPS, TOO_SMALL_STEP, drive_parameters,
                               integrate_rows, sparse_operator, work_size)
    except ImportError as exc:  # numba missing or broken on this platform
        raise SimulationError(f"solver.engine: compiled needs numba ({exc}); install it "
                              f"(pip install numba) or set solver.engine: scipy") from None

    model = eom.model
    n = model.boom.n_modes
    op = eom.polynomial_operator()
    ptr, col, val, row, ia, ib, ic = _sparse(model, op, sparse_operator)
    rows = len(eom.load_mass)
    X0 = np.ascontiguousarray(np.reshape(x0, (rows, 2 * (n + 1))), float)
    bp = np.array(sorted(set(float(b) for b in breakpoints)), float)
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            xs, stats, status, t_fail = integrate_rows(
                X0, np.asarray(eom.load_mass, float), bp, np.asarray(t_out, float),
                float(settings.rtol), float(settings.atol), drive_parameters(eom.drive), ptr, col,
                val, row, ia, ib, ic, np.ascontiguousarray(model.boom.phi_tip, float), n,
                float(model.gravity), work_size(op, n), int(settings.max_steps))
    except ZeroDivisionError:  # compiled code raises where numpy gives inf: a degenerate state
        raise SimulationError(f"integration failed ({what}): division by zero in the equations of "
                              f"motion (a degenerate linkage or mass matrix); check the crane's "
                              f"data, or try solver.engine: scipy") from None
    bad = np.flatnonzero(status != OK)
    if len(bad):
        r = int(bad[0])
        th = float(eom.drive.boom(np.array(t_fail[r]))[0])
        if status[r] == TOO_MANY_STEPS:
            raise _too_many_steps(what, float(t_fail[r]), th, t_out[-1], settings,
                                  f"{stats[r, 3] + stats[r, 4]} steps ({stats[r, 4]} rejected)")
        reason = ("step size became too small" if status[r] == TOO_SMALL_STEP
                  else "non-finite state")
        raise SimulationError(
            f"integration failed ({what}) at t = {t_fail[r]:.3f} s, theta = "
            f"{math.degrees(th):.2f} deg: {reason}; try a smaller solver.rtol, "
            f"solver.engine: scipy, another solver.method, or a longer motion time")
    eom.n_eval += int(stats[:, 0].sum())
    eom.n_steps = int(stats[:, 3].sum())
    eom.solver_stats = dict(zip(("nfev", "njev", "nlu", "n_steps", "n_rejected"),
                                stats.sum(0).tolist()))
    return xs.reshape(len(t_out), -1)


def _too_many_steps(what: str, t_s: float, theta: float, T_s: float, settings: RunSettings,
                    steps: str) -> SimulationError:
    """The solver.max_steps guard's error: what ran, how far it got, what to try."""
    return SimulationError(
        f"integration stopped ({what}) at t = {t_s:.3f} s of {T_s:g} s, theta = "
        f"{math.degrees(theta):.2f} deg: {steps} reached solver.max_steps = "
        f"{settings.max_steps}, the steps became very short; check the crane's data, try "
        f"solver.engine: scipy, or raise solver.max_steps for a very long or tight run")


def _integrate_scipy(eom: EquationsOfMotion, x0, breakpoints, t_out, settings: RunSettings,
                     what: str):
    """:func:`_integrate` with a scipy solver (``solver.method``), stepped as ``solve_ivp``
    steps it (states at t_out from each step's dense output) and stopped after
    ``settings.max_steps`` accepted steps of the run (a batch of loads is one system here; a
    scipy step retries its rejected attempts internally)."""
    import scipy.integrate

    method = getattr(scipy.integrate, settings.method)
    xs = np.empty((len(t_out), len(x0)))
    x = np.asarray(x0, float)
    n_steps = n_jac = n_lu = 0
    n_eval0 = eom.n_eval
    opts = dict(rtol=settings.rtol, atol=settings.atol)
    if len(eom.load_mass) > 1 and settings.method in ("Radau", "BDF"):
        opts["jac_sparsity"] = eom.jac_sparsity()
    for a, b in zip(breakpoints[:-1], breakpoints[1:]):
        if b <= a:
            continue
        sel = np.flatnonzero((t_out >= a) & (t_out <= b))
        i, reason, solver = 0, None, None
        try:
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                solver = method(eom.rhs, a, x, b, **opts)
                while solver.status == "running" and reason is None:
                    reason = solver.step()
                    if solver.status == "failed" or not np.all(np.isfinite(solver.y)):
                        reason = reason or "non-finite state"
                        break
                    n_steps += 1
                    j = int(np.searchsorted(t_out[sel], solver.t, side="right"))
                    if j > i:
                        xs[sel[i:j]] = solver.dense_output()(t_out[sel[i:j]]).T
                        i = j
                    if n_steps >= settings.max_steps and solver.status == "running":
                        th = float(eom.drive.boom(np.array(solver.t))[0])
                        raise _too_many_steps(what, solver.t, th, t_out[-1], settings,
                                              f"{n_steps} accepted steps")
        except (np.linalg.LinAlgError, ValueError, ZeroDivisionError) as exc:
            reason = f"{type(exc).__name__}: {exc}"
        if reason is not None or i < len(sel) or not np.all(np.isfinite(xs[sel])):
            t_fail = solver.t if solver is not None else a
            th = float(eom.drive.boom(np.array(t_fail))[0])
            raise SimulationError(
                f"integration failed ({what}) at t = {t_fail:.3f} s, theta = "
                f"{math.degrees(th):.2f} deg: {reason or 'non-finite state'}; try a smaller "
                f"solver.rtol, another solver.method, or a longer motion time")
        x = solver.y
        n_jac += getattr(solver, "njev", 0)
        n_lu += getattr(solver, "nlu", 0)
    eom.n_steps = n_steps
    eom.solver_stats = dict(nfev=eom.n_eval - n_eval0, njev=n_jac, nlu=n_lu, n_steps=n_steps)
    return xs


def _solved_kinematics(model: CraneModel, eom: EquationsOfMotion, t, xs, load_mass, kin):
    """Accelerations and the load's and tip's motion in n at the output steps, for one load
    of the batch (``kin``: the drive θ, θ̇, θ̈, ℓ, ℓ̇, ℓ̈ at t, or None to evaluate it)."""
    n = model.boom.n_modes
    m = n + 1
    q, qd = xs[:, :m], xs[:, m:]
    qdd, parts = eom.accelerations(t, q, qd, load_mass=load_mass, kin=kin)
    th, thd = parts["theta"], parts["theta_dot"]
    ell = parts["ell"]
    R = rot(th)
    tip1 = parts["tip_n1"]
    tip_r = np.asarray(model.geometry.A0) + np.einsum("tij,tj->ti", R, tip1)
    phi, phid = q[:, n], qd[:, n]
    e = np.stack([np.sin(phi), -np.cos(phi)], -1)
    et = np.stack([np.cos(phi), np.sin(phi)], -1)
    tip_v_rel = parts.get("tip_v_rel_n1")  # second order: B_C η̇
    if tip_v_rel is None:
        tip_v_rel = qd[:, :n] @ model.boom.phi_tip.T
    tip_v1 = thd[:, None] * np.stack([-tip1[:, 1], tip1[:, 0]], -1) + tip_v_rel
    load_v = (np.einsum("tij,tj->ti", R, tip_v1) + parts["ell_dot"][:, None] * e
              + (ell * phid)[:, None] * et)
    return dict(q=q, qd=qd, qdd=qdd, parts=parts, tip_r=tip_r, e=e, load_r=tip_r + ell[:, None] * e,
                load_v=load_v, load_a=np.einsum("tij,tj->ti", R, parts["load_acc_n1"]))


def jack_reaction_history(model: CraneModel, eom: EquationsOfMotion, t, xs, load_mass,
                          kin=None) -> np.ndarray:
    """F_A(t) only, from the invariant mass integrals (the sweep's fast path)."""
    k = _solved_kinematics(model, eom, t, xs, load_mass, kin)
    n = model.boom.n_modes
    p = k["parts"]
    return jack_rear_from_invariants(model, p["theta"], p["theta_dot"], p["theta_ddot"],
                                     k["q"][:, :n], k["qd"][:, :n], k["qdd"][:, :n], k["load_r"],
                                     k["load_a"], float(load_mass), _wind_at(eom, t))


def _wind_at(eom: EquationsOfMotion, t):
    """q(t)/q of the run's wind at the steps t, or None in still air."""
    return eom.drive.wind_factor(np.asarray(t, float)) if eom.model.load_case.has_wind else None


def chassis_moment_history(model: CraneModel, eom: EquationsOfMotion, t, xs, load_mass, points_m,
                           kin=None) -> np.ndarray:
    """Moment about each point P (boom plane) of the forces that the moving bodies exert on the
    chassis at A0 and B0, (n_points, nt): M_P = Σ (r − P) × F = A F_A,P, with F_A,P the fast
    path's jack reaction of a weightless chassis tipping about P, jack span A = 1 m
    (d'Alembert about P, :func:`forces.jack_rear_from_invariants`)."""
    from dataclasses import replace

    k = _solved_kinematics(model, eom, t, xs, load_mass, kin)
    n = model.boom.n_modes
    p = k["parts"]
    out = []
    for P in np.atleast_2d(np.asarray(points_m, float)):
        geo = replace(model.geometry, jack_front=(float(P[0]), float(P[1])),
                      jack_rear=(float(P[0]) - 1.0, float(P[1])))
        about = replace(model, geometry=geo, chassis_weight_N=0.0)
        out.append(1.0 * jack_rear_from_invariants(
            about, p["theta"], p["theta_dot"], p["theta_ddot"], k["q"][:, :n], k["qd"][:, :n],
            k["qdd"][:, :n], k["load_r"], k["load_a"], float(load_mass), _wind_at(eom, t)))
    return np.array(out)


def run_validity(model: CraneModel, settings: RunSettings, eom: EquationsOfMotion, t, xs,
                 load_mass: float, kin=None) -> RunValidity:
    """The validity flags of :func:`postprocess` and its constraint-drift check, from the
    states alone: swing φ, tip deflection Φ_C,y η, rope tension −m_L (p̈ + g ŷ)·e and the
    buckling ratio of the rope's axial force (:func:`modal.buckling_exceeds`)."""
    from .modal import buckling_exceeds

    n = model.boom.n_modes
    k = _solved_kinematics(model, eom, t, xs, load_mass, kin)
    th, thd = k["parts"]["theta"], k["parts"]["theta_dot"]
    F_rope = -float(load_mass) * (k["load_a"] + np.array([0.0, model.gravity]))
    tension = (F_rope * k["e"]).sum(-1)
    if not np.all(np.isfinite(tension)):
        _check_finite(model, t, th, tension[None], settings.label())
    _check_drift(model, settings, eom, t, th)
    buckling = np.zeros(len(t), bool)
    if not model.rigid:
        axial = (F_rope * np.stack([np.cos(th), np.sin(th)], -1)).sum(-1)
        buckling = buckling_exceeds(model, th, thd, axial, settings.max_buckling_ratio)
    flags = validity_flags(settings, model.geometry.tip_station, tension, k["q"][:, n],
                           k["q"][:, :n] @ model.boom.phi_nodes_y[-1], buckling)
    return RunValidity(settings, t, th, flags)


def _check_drift(model: CraneModel, settings: RunSettings, eom: EquationsOfMotion, t, th):
    """Constraint drift: the linkage's stroke s(θ(t)) against the prescribed s(t) (eq. 19)."""
    drift_t = np.abs(model.geometry.stroke_m(th) - eom.drive.motion(t)[0])
    drift = float(drift_t.max())
    if drift > settings.max_drift_m:
        i = int(np.argmax(drift_t))
        raise SimulationError(f"constraint drift {drift:.2e} m above solver.max_drift_m = "
                              f"{settings.max_drift_m:g} m ({settings.label()}) at t = {t[i]:.3f} s, "
                              f"theta = {np.degrees(th[i]):.2f} deg; try a smaller solver.rtol")


def postprocess(model: CraneModel, settings: RunSettings, eom: EquationsOfMotion, t, xs,
                load_mass: float, kin=None, include_oil: bool = True) -> SimulationResult:
    """Forces, F_A (eq. 21 and d'Alembert), energies and validity flags at the steps t, for
    the load of mass ``load_mass`` (one of the batch integrated by ``eom``)."""
    n = model.boom.n_modes
    k = _solved_kinematics(model, eom, t, xs, load_mass, kin)
    q, qd, qdd, parts = k["q"], k["qd"], k["qdd"], k["parts"]
    th, thd, thdd = parts["theta"], parts["theta_dot"], parts["theta_ddot"]
    ell = parts["ell"]
    geo = model.geometry
    b = model.boom
    tip_r, e, load_r, load_v, load_a = k["tip_r"], k["e"], k["load_r"], k["load_v"], k["load_a"]
    m_load = float(load_mass)
    upper, cyl, load, lk = moving_masses(model, th, thd, thdd, q[:, :n], qd[:, :n], qdd[:, :n],
                                         load_r, load_v, load_a, m_load, include_oil,
                                         _wind_at(eom, t))
    jf = joint_forces(model, upper, cyl, load, lk, th, tip_r)
    F_A = jack_rear_eq21(model, jf["F_A0"], jf["F_B0"])
    F_A_dal = jack_rear_dalembert(model, upper, cyl, load)
    if load.f_ext is None and model.load_case.tilt_rad == 0.0:
        tension = -m_load * ((load_a + np.array([0.0, model.gravity])) * e).sum(-1)
    else:  # the rope carries the load's weight (tilted gravity), inertia and drag
        tension = (jf["F_rope"] * e).sum(-1)
    # energy terms (the oil column is a variable mass: its energy is not a state function of
    # the mechanical system; the balance is exact with include_oil=False)
    g = model.gravity_term
    kin = upper.kinetic_energy() + cyl.kinetic_energy() + load.kinetic_energy()
    pot = upper.potential_energy(g) + cyl.potential_energy(g) + load.potential_energy(g)
    elastic = 0.5 * np.einsum("ti,ij,tj->t", q[:, :n], b.stiffness_modal, q[:, :n])
    p_piston = jf["piston_force"] * lk["s_dot"]
    p_winch = -tension * parts["ell_dot"]
    p_damp = np.einsum("ti,ij,tj->t", qd[:, :n], b.damping_modal, qd[:, :n])
    s_pres = eom.drive.motion(t)[0]
    drift_t = np.abs(lk["s"] - s_pres)
    drift = float(drift_t.max())
    energy = dict(kinetic=kin, potential=pot, elastic=elastic, piston_power=p_piston,
                  winch_power=p_winch, damping_power=p_damp)
    if load.f_ext is not None or upper.f_ext is not None:  # the wind's power on load and boom
        energy["wind_power"] = upper.external_power() + load.external_power()
    res = SimulationResult(
        settings=settings, model_name=model.name, rigid=model.rigid, t=t, theta=th,
        radius_m=geo.radius_m(th), piston_force_N=jf["piston_force"], F_A_N=F_A,
        F_A_dalembert_N=F_A_dal, F_A0_N=jf["F_A0"], F_B0_N=jf["F_B0"],
        node_deflection_m=q[:, :n] @ b.phi_nodes_y.T, node_stations_m=b.fe.s_nodes,
        swing_rad=q[:, n], rope_tension_N=tension,
        rope_length_m=ell, eta=q[:, :n],
        energy=energy,
        drift_m=drift, n_rhs=eom.n_eval, n_steps=eom.n_steps,
        theory="second_order" if b.second_order else "linear",
        F_B_N=jack_front_eq21_mirror(model, jf["F_A0"], jf["F_B0"]))
    if not model.rigid:
        # the rope force's component along the boom axis (tension positive) and the frame's
        # θ̇: the axial force state N(s, t) of the boom (docs/second_order.md)
        axis = np.stack([np.cos(th), np.sin(th)], -1)
        res.buckling_ratio = buckling_ratio_history(model, th, thd, (jf["F_rope"] * axis).sum(-1))
    if drift > settings.max_drift_m:
        i = int(np.argmax(drift_t))
        raise SimulationError(f"constraint drift {drift:.2e} m above solver.max_drift_m = "
                              f"{settings.max_drift_m:g} m ({settings.label()}) at t = {t[i]:.3f} s, "
                              f"theta = {np.degrees(th[i]):.2f} deg; try a smaller solver.rtol")
    res.flags = res.validity_flags(geo.tip_station)
    res.warnings += validity_warnings(res.flags, settings, t, th, "theta")
    return res


def validity_warnings(flags: dict, settings, t_s, angle_rad, angle_name: str) -> list[str]:
    """One ``model validity: ...`` line per flag of ``flags`` (name → bool per step) that is
    set: from which time, at which ``angle_name`` (``angle_rad`` per step), on what share of
    the steps; the limits from ``settings`` (docs/model.md, validity)."""
    texts = dict(
        slack_rope=lambda: "rope tension <= 0 (slack rope)",
        large_swing=lambda: f"load swing above {settings.max_swing_deg:g} deg",
        large_deflection=lambda: (f"tip deflection above "
                                  f"{settings.max_tip_deflection_fraction:.0%} of the boom"),
        buckling=lambda: (f"axial force above {settings.max_buckling_ratio:g} of the boom's "
                          f"buckling load"),
        rear_tipping=lambda: ("front jack reaction F_B <= 0 (the crane tips backwards over its "
                              "rear jack)"))
    lines = []
    for name, text in texts.items():
        flag = flags.get(name)
        if flag is not None and flag.any():
            i = int(np.argmax(flag))
            lines.append(f"model validity: {text()} from t = {t_s[i]:.2f} s ({angle_name} = "
                         f"{np.degrees(angle_rad[i]):.1f} deg), {flag.mean():.0%} of the steps")
    return lines
