"""The crane description as a JSON Schema (draft 2020-12), for editors and other validators.

Built from the pydantic models of :mod:`~flexcrane_cli.config.description`: pydantic writes the bounds of our annotated
number types under its own names (``gt``, ``ge``, ``lt``, ``le``); they are renamed to the
JSON Schema keywords (``exclusiveMinimum``, ``minimum``, ``exclusiveMaximum``, ``maximum``),
every property gets a title and a description with its unit (from the key's unit suffix), and
the keys of number-keyed tables (``ramp_s_by_time``, ``manufacturer_kN``) must be numbers.
The schema covers each value on its own; the cross-field checks (stations in order, the
linkage over the working range, ...) are only in ``crane-chart validate``.
"""
from __future__ import annotations

import copy

SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"

_BOUND_KEYWORDS = {"gt": "exclusiveMinimum", "ge": "minimum", "lt": "exclusiveMaximum",
                   "le": "maximum"}

#: unit suffix of a key -> unit (longest suffixes first)
_UNITS = (("_kg_m3", "kg/m³"), ("_m_s2", "m/s²"), ("_m2_per_t", "m²/t"), ("_m_s", "m/s"),
          ("_m2", "m²"), ("_percent", "%"), ("_kN", "kN"), ("_Pa", "Pa"), ("_deg", "deg"),
          ("_N", "N"), ("_m", "m"), ("_s", "s"))

#: a JSON object key that reads as a positive number (a YAML float key becomes "30.0" in JSON)
POSITIVE_NUMBER_KEY = r"^\+?(?=[^eE]*[1-9])(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$"


#: descriptions of the sections (the $defs), docs/model.md sections in brackets
SECTION_DESCRIPTIONS = {
    "CraneConfig": "A mobile crane with a flexible boom (docs/model.md)",
    "Points": "points of the chassis and the linkage in the fixed frame, x towards the load, "
              "y up (m; docs/model.md §1)",
    "Chassis": "chassis and superstructure (docs/model.md §6.1)",
    "Boom": "body 1, the flexible boom A0-C (docs/model.md §3)",
    "Section": "hollow section of the boom (docs/model.md §3.1)",
    "Station": "a boom station: section height and width at a distance from A0",
    "Modes": "fixed-interface modes per family (docs/model.md §3.3)",
    "Bracket": "body 2, the bracket rod A0-D with the rod eye D (docs/model.md §1, §2)",
    "Piston": "body 3, piston and rod from the piston head B to D (docs/model.md §2)",
    "Cylinder": "body 4, the cylinder tube from B0 with its oil column (docs/model.md §2)",
    "Rope": "body 5, rigid rope from the tip C to the hook load (docs/model.md §4)",
    "Motion": "the luffing motion: profile, working range, times, ramps (docs/model.md §4)",
    "Solver": "time integration (docs/model.md §5)",
    "Validity": "limits beyond which runs are flagged (docs/model.md §7)",
    "Chart": "load-chart radii, search and rating (docs/model.md §6)",
    "Wind": "in-service wind in the boom plane, pushing the load outward (docs/load_cases.md §1)",
    "Ground": "the stand's slope: gravity tilted toward the load (docs/load_cases.md §2)",
    "Hoist": "lifting the load off the ground, crane-chart simulate --motion lift_off "
             "(docs/load_cases.md §3)",
}


def unit_of(key: str) -> str | None:
    """The unit named by a key's suffix (``length_m`` -> m), or None."""
    for suffix, unit in _UNITS:
        if key.endswith(suffix):
            return unit
    return None


def _title(key: str) -> str:
    unit = unit_of(key)
    words = key
    if unit is not None:
        words = key[: -len(next(s for s, u in _UNITS if key.endswith(s)))]
    words = words.replace("_", " ")
    words = words[:1].upper() + words[1:]
    return f"{words} ({unit})" if unit else words


def _rename_bounds(node):
    if isinstance(node, dict):
        for old, new in _BOUND_KEYWORDS.items():
            if old in node and new not in node:
                node[new] = node.pop(old)
        for v in node.values():
            _rename_bounds(v)
    elif isinstance(node, list):
        for v in node:
            _rename_bounds(v)


def _annotate_properties(node):
    """Titles and unit-bearing descriptions on every property; number keys for tables."""
    if isinstance(node, dict):
        for key, prop in (node.get("properties") or {}).items():
            unit = unit_of(key)
            prop["title"] = _title(key)
            ref = prop.get("$ref", "").rsplit("/", 1)[-1]
            desc = (prop.get("description") or SECTION_DESCRIPTIONS.get(ref)
                    or _title(key).split(" (")[0].lower())
            if unit and f"({unit})" not in desc and f" in {unit}" not in desc:
                desc = f"{desc} ({unit})"
            prop["description"] = desc
            for branch in [prop, *prop.get("anyOf", [])]:
                if branch.get("type") == "object" and "additionalProperties" in branch \
                        and branch["additionalProperties"] is not False:
                    branch["propertyNames"] = {"pattern": POSITIVE_NUMBER_KEY}
        for v in node.values():
            _annotate_properties(v)
    elif isinstance(node, list):
        for v in node:
            _annotate_properties(v)


def crane_json_schema() -> dict:
    """JSON Schema (draft 2020-12) of the crane description YAML."""
    from .description import CraneConfig

    schema = copy.deepcopy(CraneConfig.model_json_schema())
    for name, d in schema.get("$defs", {}).items():
        if name in SECTION_DESCRIPTIONS:
            d["description"] = SECTION_DESCRIPTIONS[name]
    _rename_bounds(schema)
    _annotate_properties(schema)
    schema.pop("title", None)
    return {"$schema": SCHEMA_DIALECT,
            "title": "flexcrane crane description",
            "description": "A mobile crane with a flexible boom for crane-chart (SI units, "
                           "angles in degrees; docs/model.md). Cross-field consistency is "
                           "checked by `crane-chart validate`, not by this schema.",
            **schema}
