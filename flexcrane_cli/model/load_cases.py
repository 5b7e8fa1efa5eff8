"""The load cases beyond still air on level ground (docs/load_cases.md): wind on the hook load
and on the boom, and the stand's slope, as data of the crane model.

Frames. The crane frame n (x toward the load along the carrier, y normal to the carrier) is
tilted by the stand's slope α = atan(tilt_percent / 100) toward the load, front down. In n,

  gravity  g⃗ = g (sin α, −cos α),      so every "a + g ŷ" of d'Alembert becomes a + γ,
  γ = (−g sin α, g cos α);
  the horizontal wind direction X̂ = (cos α, sin α)  (the wind blows in the boom plane and
  pushes the load outward: the worst direction for the load-side tipping edge).

In the boom frame n¹ (turned by θ) both depend on θ − α only: Ŷ¹ = (sin(θ − α), cos(θ − α)),
X̂¹ = (cos(θ − α), −sin(θ − α)). With α = 0 every expression reduces to the level crane's
bit for bit (θ − 0.0 = θ), and with no wind the new terms are never evaluated.

Wind (the drag formula of the crane standards, e.g. EN 13001-2): q = ½ ρ v², F = q · c · A.
  hook load:  A = load_area_m2_per_t × m_L / 1000 or load_area_m2, acting on the load;
  boom:       per unit length q · c_B · b(s) · |sin(θ − α)|, horizontal: b(s) the section's
              width (the face the in-plane wind sees), b(s)·|sin(θ − α)| the projected width
              normal to the horizontal wind; distributed over the boom's quadrature points.
Gust (dynamic curves): the wind speed rises from still air with the (1 − cos) shape of the
IEC 61400-1 coherent gust, v(t) = v · ½ (1 − cos(π t / T_g)) for t < T_g, then v; the rise
time T_g = :data:`GUST_RISE_S`. The static curve takes the steady wind v.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: Rise time of the gust (s), an assumption: the config's wind speed read as a 3-second gust
#: speed, the in-service wind speed of the crane standards; docs/load_cases.md §1.
GUST_RISE_S = 3.0


def gust_factor(t, rise_s: float):
    """q(t) / q: the dynamic pressure of the gust over its peak, ((1 − cos(π t/T_g)) / 2)²
    for 0 ≤ t < T_g, 1 after; ``rise_s`` 0: steady wind (1 at all times)."""
    if rise_s <= 0:
        return np.ones_like(np.asarray(t, float)) if np.ndim(t) else 1.0
    tt = np.clip(np.asarray(t, float), 0.0, rise_s)
    s = 0.5 * (1.0 - np.cos(math.pi * tt / rise_s))
    return s * s if np.ndim(t) else float(s * s)


@dataclass(frozen=True)
class LoadCase:
    """Wind and slope of one chart (docs/load_cases.md); the default is still air, level."""

    tilt_rad: float = 0.0
    tilt_direction_rad: float = 0.0
    wind_speed_m_s: float = 0.0
    air_density_kg_m3: float = 1.25
    load_drag_area_m2_per_kg: float = 0.0  # c · A per kg of hook load (c · A_per_t / 1000)
    load_drag_area_m2: float = 0.0  # c · A of a load of any mass
    boom_drag_coefficient: float = 0.0
    #: b(s_g) × length weight of each quadrature point of the boom (m²): its side area
    boom_width_area_m2: np.ndarray | None = field(default=None, compare=False, repr=False)
    chassis_cg_y_m: float = 0.0  # y of F_C (with the counterweight), used only when tilted

    @property
    def dynamic_pressure_Pa(self) -> float:
        """q = ½ ρ v² at the full wind speed."""
        return 0.5 * self.air_density_kg_m3 * self.wind_speed_m_s ** 2

    @property
    def has_wind(self) -> bool:
        return self.dynamic_pressure_Pa > 0 and (
            self.load_drag_area_m2_per_kg > 0 or self.load_drag_area_m2 > 0
            or self.boom_drag_coefficient > 0)

    @property
    def load_drag_is_affine(self) -> bool:
        """The load's drag per kg does not depend on its mass (area per t, or no wind): the
        swing is then independent of the load and F_A affine in W (rigid chart, exact)."""
        return not (self.has_wind and self.load_drag_area_m2 > 0)

    def load_wind_N(self, load_mass_kg, factor=1.0):
        """Drag on the hook load, F = q · c · A (N), at ``factor`` × the full pressure."""
        q = self.dynamic_pressure_Pa * np.asarray(factor, float)
        return q * (self.load_drag_area_m2_per_kg * np.asarray(load_mass_kg, float)
                    + self.load_drag_area_m2)

    def boom_wind_N(self, theta, factor=1.0):
        """q · c_B · |sin(θ − α)|: the boom's drag per m² of its side area (N/m²); times the
        quadrature points' side areas gives their forces, horizontal (X̂)."""
        q = self.dynamic_pressure_Pa * np.asarray(factor, float)
        return q * self.boom_drag_coefficient * np.abs(np.sin(np.asarray(theta, float) - self.tilt_rad))

    def gravity_term(self, g: float):
        """γ = (−g sin α, g cos α): the term added to every acceleration in d'Alembert's
        balance (g for a level stand, as before)."""
        if self.tilt_rad == 0.0:
            return g
        return np.array([-g * math.sin(self.tilt_rad), g * math.cos(self.tilt_rad)])

    @property
    def wind_direction(self) -> np.ndarray:
        """X̂ in the crane frame n."""
        return np.array([math.cos(self.tilt_rad), math.sin(self.tilt_rad)])


def boom_drag_vectors(boom, lc: LoadCase):
    """Σ λ_g Φ_x,g, Σ λ_g Φ_y,g and Σ λ_g G_g over the quadrature points (λ_g their side areas):
    the modal force of a unit drag per m² (n¹ components: x along, y normal to the chord) and
    its foreshortening part (second order: B_g = Φ_g − e_x (G_g η)ᵀ)."""
    n = boom.n_modes
    lam = lc.boom_width_area_m2
    if lam is None or n == 0:
        return np.zeros(n), np.zeros(n), np.zeros((n, n))
    lx = lam @ boom.phi_cloud[:, 0, :]
    ly = lam @ boom.phi_cloud[:, 1, :]
    lg = (np.einsum("g,gij->ij", lam, boom.fs_cloud) if boom.fs_cloud is not None
          else np.zeros((n, n)))
    return lx, ly, lg


def load_case_from_config(cfg, fe, chassis_cg_y_m: float) -> LoadCase:
    """The :class:`LoadCase` of a config (its ``wind`` and ``ground`` sections; none: still air
    on level ground). ``fe``: the boom's FE model (its quadrature points and sections)."""
    w, gr = getattr(cfg, "wind", None), getattr(cfg, "ground", None)
    kw = {}
    if gr is not None:
        kw.update(tilt_rad=math.atan(gr.tilt_percent / 100.0),
                  tilt_direction_rad=math.radians(gr.tilt_direction_deg))
    if w is not None:
        per_t = w.load_area_m2_per_t or 0.0
        area = w.load_area_m2 or 0.0
        spec = fe.spec
        A = spec.section_at(fe.cloud_s)[0]
        width = np.interp(fe.cloud_s, spec.station_s_m, spec.station_width_m)
        length = fe.cloud_m / (spec.density_kg_m3 * A)  # the quadrature weights (m)
        kw.update(wind_speed_m_s=w.speed_m_s, air_density_kg_m3=w.air_density_kg_m3,
                  load_drag_area_m2_per_kg=w.load_drag_coefficient * per_t / 1000.0,
                  load_drag_area_m2=w.load_drag_coefficient * area,
                  boom_drag_coefficient=w.boom_drag_coefficient,
                  boom_width_area_m2=width * length)
    return LoadCase(chassis_cg_y_m=chassis_cg_y_m, **kw)
