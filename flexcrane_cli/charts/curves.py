"""Plan and run the curves of one crane's chart: the dispatch from a :class:`plan.CurveTask` to
the search that computes it (full-range :mod:`.chart`, operator motions
:mod:`.operator_curves`, slewing sectors :mod:`.sectors`, the slewing motion
:mod:`.slew_chart`)."""
from __future__ import annotations

import numpy as np

from .chart import run_task
from .operator_curves import run_operator_task
from .plan import BuiltCrane, CurveTask, curve_tasks
from .sectors import run_sector_task, sector_tasks
from .slew_chart import run_slew_task, slew_tasks


def plan_curves(crane: BuiltCrane, motion: str | None = None, slew: str | None = None,
                slew_motion: bool = False) -> list[CurveTask]:
    """Every curve of one crane's chart: :func:`curve_tasks` (``motion`` None: every definition
    the config covers), with ``slew`` (when the chart has the paper's full-range motion) the
    sector tasks of :func:`sectors.sector_tasks`, with ``slew_motion`` the slewing-motion tasks
    of :func:`slew_chart.slew_tasks`."""
    tasks = curve_tasks(crane, motion)
    if slew and any(t.motion == "full" for t in tasks):
        tasks += sector_tasks(crane, slew)
    if slew_motion:
        tasks += slew_tasks(crane)
    return tasks


def run_curve(task: CurveTask, progress=None) -> dict:
    """The rows of one curve task and its search statistics (``kind`` 'chart' or 'sector')."""
    if task.sectors:
        return run_sector_task(task)
    if task.slew:
        return run_slew_task(task, progress)
    if task.motion != "full":
        return run_operator_task(task, progress)
    return run_task(task, progress)


def run_curve_safely(task: CurveTask) -> dict:
    """:func:`run_curve`, with a failure returned as ``{'error': message}`` (the other curves and
    configs still finish); progress events go to ``task.progress_queue`` when it is set."""
    from ..dynamics.simulate import SimulationError

    q = task.progress_queue
    kind = dict(kind="sector" if task.sectors else "slew" if task.slew else "chart", label=task.label)
    try:
        return run_curve(task, q.put if q is not None else None)
    except SimulationError as exc:
        return dict(error=str(exc), **kind)
    except (ArithmeticError, ValueError, MemoryError, np.linalg.LinAlgError) as exc:
        return dict(error=f"numerical failure: {type(exc).__name__}: {' '.join(str(exc).split())[:200]}; "
                          f"check the crane's data or try another solver.method", **kind)
    except Exception as exc:  # a bug: this curve fails, the other configs still finish
        return dict(error=f"internal error: {type(exc).__name__}: {' '.join(str(exc).split())[:200]}",
                    **kind)
