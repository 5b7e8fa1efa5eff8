"""The lift planner's part of a crane description (docs/lift_planning.md): the outrigger pads
(how the four share the load, the bearing area under each, the allowed ground pressure) and
the rating presets of the standards beside chart.safety_factor / chart.stability_percent."""
from __future__ import annotations

from typing import Optional

from pydantic import BaseModel, ConfigDict, Field, model_validator
from pydantic_core import PydanticCustomError

from .messages import _g
from .values import Point, Positive, _choice

#: Rating presets (docs/lift_planning.md §4): the rule they set, its value, and the words the
#: chart prints (the source, short).
RATING_PRESETS = {
    "asme_b30_5_outriggers": ("stability_percent", 85.0,
                              "ASME B30.5 §5-1.1.1, on outriggers fully extended"),
    "asme_b30_5_crawler": ("stability_percent", 75.0,
                           "ASME B30.5 §5-1.1.1, crawler without outriggers"),
    "paper_manufacturer_1_5": ("safety_factor", 1.5,
                               "the paper's manufacturer (COLES): allowable = tipping / 1.5"),
}
PAD_ORDER = "front right, front left, rear left, rear right (the footprint's jacks)"


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, defer_build=True)


def _consistency(problems: list[str]):
    raise PydanticCustomError("cfg_consistency", "{problems}", {"problems": "\n".join(problems)})


class Pads(_Model):
    """The outrigger pads (docs/lift_planning.md §1, §2). The carrier is rigid on four elastic
    pads; ``equal_stiffness`` (the usual assumption) or ``given_stiffness`` (k per pad, e.g. a
    soft spot: only the ratios matter)."""

    support: _choice("equal_stiffness", "given_stiffness") = Field(
        "equal_stiffness", description="how the four pads share the load: a rigid carrier on "
                                       "pads of equal stiffness, or of the given stiffnesses")
    stiffness_N_per_m: Optional[list[Positive]] = Field(
        None, description=f"given_stiffness only: the four pad stiffnesses, {PAD_ORDER}")
    bearing_size_m: Optional[Point] = Field(
        None, description="length x width (m) of the pad or mat under every jack (give this or "
                          "bearing_sizes_m)")
    bearing_sizes_m: Optional[list[Point]] = Field(
        None, description=f"length x width (m) of the pad or mat under each jack, {PAD_ORDER}")
    allowed_pressure_kPa: Optional[Positive] = Field(
        None, description="allowed bearing pressure of the ground (kPa): the mat size needed "
                          "for it is reported")

    @model_validator(mode="after")
    def _consistent(self):
        out = []
        if self.support == "given_stiffness" and (self.stiffness_N_per_m is None
                                                  or len(self.stiffness_N_per_m) != 4):
            n = "missing" if self.stiffness_N_per_m is None else f"{len(self.stiffness_N_per_m)} values"
            out.append(f"pads.stiffness_N_per_m: {n}: support given_stiffness needs four "
                       f"stiffnesses (N/m), {PAD_ORDER}")
        if self.support == "equal_stiffness" and self.stiffness_N_per_m is not None:
            out.append("pads.stiffness_N_per_m: given with support equal_stiffness: give it only "
                       "with support: given_stiffness")
        if self.bearing_size_m is not None and self.bearing_sizes_m is not None:
            out.append("pads.bearing_sizes_m: given with pads.bearing_size_m: give one size for "
                       "every jack or four sizes, not both")
        if self.bearing_sizes_m is not None and len(self.bearing_sizes_m) != 4:
            out.append(f"pads.bearing_sizes_m: {len(self.bearing_sizes_m)} sizes: give four, "
                       f"{PAD_ORDER}")
        for i, size in enumerate(self.bearing_sizes_m or [self.bearing_size_m]):
            if size is not None and not (size[0] > 0 and size[1] > 0):
                key = "pads.bearing_size_m" if self.bearing_sizes_m is None else f"pads.bearing_sizes_m[{i}]"
                out.append(f"{key}: [{_g(size[0])}, {_g(size[1])}]: length and width must be > 0 (m)")
        if out:
            _consistency(out)
        return self


def crane_pads_problems(cfg) -> list[str]:
    """Across sections: pads need the footprint (the jacks in plan)."""
    if getattr(cfg, "pads", None) is not None and cfg.footprint is None:
        return ["pads: given without a footprint section: the pad forces need the four jacks in "
                "plan (footprint.jack_*_m; docs/lift_planning.md)"]
    return []


def apply_rating_preset(data):
    """``chart.rating_preset`` (before validation): sets the rule and value it stands for
    (chart.stability_percent or chart.safety_factor); a conflicting value is one problem."""
    if not isinstance(data, dict):
        return data
    name = data.get("rating_preset")
    if not isinstance(name, str) or name not in RATING_PRESETS:
        return data  # missing, or reported by the field's own check
    rule, value, _ = RATING_PRESETS[name]
    other = "safety_factor" if rule == "stability_percent" else "stability_percent"
    if data.get(other) is not None:
        _consistency([f"chart.{other}: {_g(data[other])}: given with chart.rating_preset {name} "
                      f"(which sets chart.{rule} = {_g(value)}); the rating basis must be single: "
                      f"give the preset or a factor/percent"])
    given = data.get(rule)
    if given is not None:
        try:
            same = float(given) == value
        except (TypeError, ValueError):
            same = False
        if not same:
            _consistency([f"chart.{rule}: {_g(given)}: chart.rating_preset {name} sets it to "
                          f"{_g(value)}; give the preset or the value, not both"])
    return dict(data, **{rule: value})


def preset_words(chart_cfg) -> str:
    """' (ASME B30.5 §5-1.1.1, on outriggers fully extended)' for a chart with a preset."""
    name = getattr(chart_cfg, "rating_preset", None)
    return f" ({RATING_PRESETS[name][2]})" if name in RATING_PRESETS else ""
