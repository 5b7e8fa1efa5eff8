"""Messages about a crane description: :class:`ConfigError` (one line per problem, naming the
key) and the small formatters every check uses to show a value (``key.path: value: allowed``).

The bottom of the config layer: imports nothing of the package."""
from __future__ import annotations

import math

class ConfigError(Exception):
    """A problem with a crane description; ``str()`` is one line per problem, naming the key."""

    def __init__(self, problems: list[str], source: str = ""):
        self.problems = problems
        self.source = source
        prefix = f"{source}: " if source else ""
        super().__init__("\n".join(prefix + p for p in problems))


def _g(x) -> str:
    """A number for a message: exact for given values, short for derived ones."""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x) if abs(x) < 10**30 else f"{str(x)[:12]}...({len(str(abs(x)))} digits)"
    if isinstance(x, float):
        if math.isnan(x):
            return ".nan"
        if math.isinf(x):
            return ".inf" if x > 0 else "-.inf"
        return f"{x:.12g}"
    return str(x)


def _d(x: float) -> str:
    """A derived number, 4 significant digits."""
    return f"{x:.4g}"


def _one_line(s: str) -> str:
    return " ".join(str(s).split())


def _show(v, limit: int = 60) -> str:
    """A given value as the user would write it in YAML, on one line and at most ~limit chars."""
    def rec(x, depth=0) -> str:
        if depth > 3:
            return "..."
        if x is None:
            return "null"
        if isinstance(x, (bool, float)):
            return _g(x)
        if isinstance(x, int):
            return _g(x)
        if isinstance(x, str):
            return repr(x if len(x) <= limit else x[:limit] + "...")
        if isinstance(x, (list, tuple)):
            return "[" + ", ".join(rec(y, depth + 1) for y in list(x)[:20]) + \
                (", ...]" if len(x) > 20 else "]")
        if isinstance(x, dict):
            items = list(x.items())[:20]
            return "{" + ", ".join(f"{rec(k, depth + 1)}: {rec(y, depth + 1)}" for k, y in items) + \
                (", ...}" if len(x) > 20 else "}")
        return _one_line(repr(x))

    try:
        s = _one_line(rec(v))
    except Exception:  # pragma: no cover - defensive
        s = "<value>"
    return s if len(s) <= limit else s[: limit - 3] + "..."


# the unit of a key, from its name (messages name the key's unit)
_KEY_UNITS = (("_kg_m3", "kg/m3"), ("_m_s2", "m/s2"), ("_m2_per_t", "m2/t"), ("_m_s", "m/s"),
              ("_m2", "m2"), ("_percent", "%"), ("_Pa", "Pa"), ("_kN", "kN"), ("_N", "N"),
              ("_deg", "deg"), ("_m", "m"), ("_s", "s"))
_UNIT_OVERRIDES = {"ramp_s_by_time": "s", "stability_percent": "%"}


def _key_unit(name: str | None) -> str:
    """The unit in a key's name: ``youngs_modulus_Pa`` -> 'Pa', ``damping_ratio`` -> ''."""
    if not name:
        return ""
    if name in _UNIT_OVERRIDES:
        return _UNIT_OVERRIDES[name]
    for suffix, unit in _KEY_UNITS:
        if name.endswith(suffix):
            return unit
    return ""
