"""The boom's quasi-static deflection along a motion, and the history table of ``simulate``.

The quasi-static deflection at boom angle θ is the static equilibrium of the boom at rest at θ
under gravity and the hook load on a vertical rope (:func:`~flexcrane_cli.dynamics.equations.static_equilibrium`,
K η = −g (sin θ P_x + cos θ P_y) − m_L g Φ_Cᵀ Rᵀ ŷ). Subtracted from a run's deflection it leaves
the dynamic part — boom vibration and the effect of the load swing — which is what the
spectrum and the spectrogram of ``tip_response.png`` analyse (docs/simulate.md).
A slow run converges to it (tests/test_response.py).
"""
from __future__ import annotations

import numpy as np

from ..geometry.stations import deflection_column
from .equations import static_equilibrium
from ..model.crane import CraneModel

QUASI_STATIC_PREFIX = "quasi_static_"


def quasi_static_deflection_m(model: CraneModel, theta_rad, load_kN: float) -> np.ndarray:
    """(nt, n_nodes) transverse node deflections [m] of the boom at rest at each θ, hook load
    ``load_kN`` on a vertical rope; zeros for a rigid boom."""
    theta = np.atleast_1d(np.asarray(theta_rad, float))
    b = model.boom
    if b.n_modes == 0:
        return np.zeros((len(theta), b.phi_nodes_y.shape[0]))
    m_load = load_kN * 1000.0 / model.gravity
    eta = static_equilibrium(model, theta, m_load)  # every θ in one batched solve
    return eta @ b.phi_nodes_y.T


def history_columns(result, model: CraneModel) -> dict[str, np.ndarray]:
    """The columns of ``history.csv``: the run's (:meth:`SimulationResult.columns`) plus, per
    node, the quasi-static deflection ``quasi_static_defl_node<j>_s<s>m_m`` at the run's θ(t)."""
    s_nodes = model.boom.fe.s_nodes
    cols = result.columns(s_nodes)
    qs = quasi_static_deflection_m(model, result.theta, result.settings.load_kN)
    cols.update({QUASI_STATIC_PREFIX + deflection_column(j + 1, float(s)): qs[:, j]
                 for j, s in enumerate(s_nodes)})
    return cols
