"""The chart work of one crane as data (docs/architecture.md, "One way through").

A sweep reads each config once, builds its model once (:class:`BuiltCrane`), plans every curve
it needs as a :class:`CurveTask` (one per motion time and direction: the paper's full-range
curve, an operator motion, or every slewing sector of one motion), runs the tasks anywhere
(:func:`curves.run_curve` is a pure function of its task: the workers receive the plan, never
a path to re-read), and assembles the charts from the rows.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

from ..model.crane import CraneModel, build_model


@dataclass(frozen=True)
class BuiltCrane:
    """One crane as the chart layer sees it: its validated description and its model.

    ``model`` is the crane as its config describes it (flexible unless ``boom.rigid``): the
    static curve and the sector statics use it. ``rigid`` (``--rigid``) makes every run use
    the same crane with a rigid boom (:meth:`CraneModel.as_rigid`, derived, not rebuilt)."""

    cfg: object  # config.description.CraneConfig
    model: CraneModel
    rigid: bool = False

    @classmethod
    def build(cls, cfg, rigid: bool = False) -> "BuiltCrane":
        return cls(cfg, build_model(cfg), bool(rigid))

    @cached_property
    def run_model(self) -> CraneModel:
        """The model every simulation of this crane uses."""
        return self.model.as_rigid() if self.rigid and not self.model.rigid else self.model

    def sag_ratio(self, radii_m):
        """:func:`tipping.sag_ratio` of the run model at the radii, computed once per crane (the
        planner computes it before the tasks go to the workers: every curve's first guess)."""
        import numpy as np

        from .tipping import sag_ratio

        key = tuple(float(r) for r in radii_m)
        cache = self.__dict__.setdefault("_sag_ratio", {})
        if key not in cache:
            m = self.run_model
            cache[key] = (np.ones(len(key)) if m.rigid or m.boom.n_modes == 0 else
                          sag_ratio(m, m.geometry.theta_at_radius(np.array(key))))
        return cache[key]


@dataclass(frozen=True)
class CurveTask:
    """One chart curve to compute: a motion time and direction of one crane, for the paper's
    full-range motion or an operator motion (``motion``), or, with ``sectors``, the dynamic
    curves of every slewing sector of the full-range motion."""

    crane: BuiltCrane
    motion_time_s: float
    direction: str
    radii_m: tuple
    tolerance_kN: float
    motion: str = "full"  # motion.MOTION_KINDS (docs/operator_motions.md)
    sectors: tuple = ()  # ((name, lo_rad, hi_rad), ...): a slewing-sector task
    slew: tuple = ()  # (from_rad, to_rad): a slewing-motion task (docs/slewing_motion.md)
    ramp_s: float | None = None
    tag: str = ""  # who asked (the sweep's output folder name), echoed in progress events
    # where progress events go: anything with ``put`` (a multiprocessing manager's queue reaches
    # worker processes); not part of the task's identity
    progress_queue: object = field(default=None, compare=False, repr=False)

    @property
    def rigid(self) -> bool:
        return self.crane.rigid

    @property
    def is_sector(self) -> bool:
        return bool(self.sectors)

    @property
    def is_slew(self) -> bool:
        return bool(self.slew)

    @property
    def label(self) -> str:
        if self.slew:
            lo, hi = (math.degrees(a) for a in self.slew)
            return f"{self.motion_time_s:g} s slew {lo:g} to {hi:g} deg"
        if self.sectors:
            return f"{self.motion_time_s:g} s {self.direction}, slewing sectors"
        what = self.direction if self.motion == "full" else self.motion
        return f"{self.motion_time_s:g} s {what}"


def curve_tasks(crane: BuiltCrane, motion: str | None = None) -> list[CurveTask]:
    """One task per motion definition, motion time and direction: ``motion`` alone, or (None:
    the default chart) every definition of ``chart.covered_motions``
    (:func:`coverage.chart_definitions`). The full-range motion runs in every direction of the
    config; an operator motion has one direction of its own (from_radius up, to_radius and
    lmi_stop down), and the default chart has it when the config's (or ``--directions``)
    directions include it."""
    from .coverage import chart_definitions, definition_directions

    cfg = crane.cfg
    radii = tuple(float(r) for r in cfg.chart.radii_m)
    crane.sag_ratio(radii)  # once, here: it travels with the tasks
    tasks = []
    for kind in chart_definitions(cfg, motion):
        dirs = definition_directions(cfg, kind, alone=motion is not None)
        tasks += [CurveTask(crane, float(T), d, radii, float(cfg.chart.tolerance_kN), motion=kind)
                  for T in cfg.motion.times_s for d in dirs]
    return tasks


def progress_reporter(task, progress, t0: float):
    """``report(event, log=None)``: sends one progress event of ``task`` to ``progress`` (None:
    nothing), a dict ``tag``, ``label``, ``event``, ``n_batches``, ``n_simulations`` (of the
    :class:`~.tipping.SearchLog` ``log``) and ``elapsed_s`` since ``t0``
    (``time.perf_counter``). A failing ``progress`` (e.g. its queue is gone) never breaks the
    computation."""
    import time

    def report(event, log=None):
        if progress is None:
            return
        try:
            progress(dict(tag=task.tag, label=task.label, event=event,
                          n_batches=log.n_batches if log else 0,
                          n_simulations=log.n_simulations if log else 0,
                          elapsed_s=time.perf_counter() - t0))
        except Exception:  # progress must never break the computation
            pass

    return report
