"""Chart families (docs/families.md): a base crane plus named variations, expanded to
one validated crane per combination (the family summary of their charts:
:mod:`flexcrane_cli.io.family_summary`).

A family file (YAML)::

    family: coles930-variants         # name: the output folder
    base: coles930.yaml               # the base crane, relative to this file
    set: {chassis.counterweight_x_m: -0.6}      # optional: changes applied to every member
    variations:                       # key path -> list of values (one member per value)
      chassis.counterweight_N: [0.0, 20000.0, 40000.0]
    options:                          # optional: named options setting several keys at once
      outriggers:
        wide: {footprint.jack_front_left_m: [4.6, 2.05], ...}

Members are the Cartesian product of the variations and options, named by their values, e.g.
``counterweight_N-20000_outriggers-wide``. Key paths are dotted, with ``[i]`` for list items
(``boom.stations[1].height_m``). Every problem names the member and the key.
"""
from __future__ import annotations

import copy
import itertools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path


from .messages import ConfigError
from .reading import (check_output_name, config_name, load_config, parse_config, read_yaml,
                      read_yaml_data)
from .values import FORMULA_TEXT, starts_formula

FAMILY_KEYS = ("family", "description", "base", "set", "variations", "options")
#: Members of one family at most (each is a whole chart), counted before any is built.
MAX_FAMILY_MEMBERS = 100
#: Names of option groups and options: they become member names, summary columns and cells.
_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,63}")
_PATH_RE = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")
_FULL_PATH_RE = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*|\[\d+\])*")


@dataclass(frozen=True)
class Member:
    """One crane of a family: its label, the values that define it and the validated config."""

    label: str
    values: dict
    cfg: object


@dataclass
class SweepInput:
    """One crane for ``sweep``: output name, source path, a loader (may raise ConfigError)."""

    name: str
    path: object
    load: object
    family: str | None = None
    values: dict = field(default_factory=dict)
    error: ConfigError | None = None  # a family file that cannot be expanded


def is_family(data) -> bool:
    return isinstance(data, dict) and "family" in data


def _split_path(key: str) -> list:
    """'boom.stations[1].height_m' -> ['boom', 'stations', 1, 'height_m']."""
    if not _FULL_PATH_RE.fullmatch(key):
        raise ValueError("not a key path")
    return [m.group(1) if m.group(1) is not None else int(m.group(2))
            for m in _PATH_RE.finditer(key)]


def set_key(data: dict, key: str, value) -> None:
    """data[key path] = value (intermediate mappings are created; list items must exist)."""
    try:
        parts = _split_path(key)
    except ValueError:
        raise ValueError(f"{key!r} is not a key path (dotted names, [i] for list items)") from None
    node = data
    for i, p in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        if isinstance(p, int):
            if not isinstance(node, list) or p >= len(node):
                raise ValueError(f"{key}: item [{p}] does not exist in the base crane")
            node = node[p]
            continue
        if not isinstance(node, dict):
            raise ValueError(f"{key}: '{p}' is not inside a mapping in the base crane")
        if p not in node or node[p] is None:
            node[p] = [] if isinstance(nxt, int) else {}
        node = node[p]
    last = parts[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise ValueError(f"{key}: item [{last}] does not exist in the base crane")
    elif not isinstance(node, dict):
        raise ValueError(f"{key}: '{last}' is not inside a mapping in the base crane")
    node[last] = value


def _label_value(v) -> str:
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e15:
        v = int(v)
    text = v if isinstance(v, str) else (f"{v:g}" if isinstance(v, float) else str(v))
    return re.sub(r"[^A-Za-z0-9.+-]+", "", text.replace(" ", "")) or "value"


def expand_family(data: dict, source: str, base_dir: Path) -> tuple[str, list[Member]]:
    """The family's name and its validated members; ConfigError naming the member and key."""
    def bad(line):
        raise ConfigError([line], source)

    unknown = [k for k in data if k not in FAMILY_KEYS]
    if unknown:
        bad(f"{unknown[0]}: unknown key of a family file; allowed: {', '.join(FAMILY_KEYS)}")
    name = data.get("family")
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.+-]*", name):
        bad(f"family: {name!r}: must be a name (letters, digits, _ . + -): the output folder")
    base_ref = data.get("base")
    if base_ref is None:
        base, base_src = read_yaml(None)
    else:
        base = read_base(base_ref, base_dir, bad)
    fixed = data.get("set") or {}
    variations = data.get("variations") or {}
    options = data.get("options") or {}
    for key, what in (("set", fixed), ("variations", variations), ("options", options)):
        if not isinstance(what, dict):
            bad(f"{key}: must be a mapping")
    axes = []  # per axis: (label part, {key path: value}, {summary column: value}, title part)
    for key, values in variations.items():
        if not isinstance(values, list) or not values:
            bad(f"variations.{key}: {values!r}: must be a non-empty list of values")
        if not isinstance(key, str) or not _FULL_PATH_RE.fullmatch(key):
            bad(f"variations: {str(key)[:80]!r}: not a key path (dotted names, [i] for list "
                f"items)")
        for v in values:
            if isinstance(v, str) and starts_formula(v):
                bad(f"variations.{key}: {v[:40]!r}: {FORMULA_TEXT}")
        leaf = _leaf(key)
        axes.append([(f"{leaf}-{_label_value(v)}", {key: v}, {key: v}, f"{leaf}={_label_value(v)}")
                     for v in values])
    for group, opts in options.items():
        if not isinstance(group, str) or not _NAME_RE.fullmatch(group):
            bad(f"options: {str(group)[:80]!r}: an option group name must be a name of letters, "
                f"digits, _ . + - (at most 64, starting with a letter or digit): it names "
                f"members and a column of the family summary")
        if not isinstance(opts, dict) or not opts or not all(isinstance(o, dict) for o in opts.values()):
            bad(f"options.{group}: must map option names to mappings of key path -> value")
        for o in opts:
            if not isinstance(o, str) or not _NAME_RE.fullmatch(o):
                bad(f"options.{group}: {str(o)[:80]!r}: an option name must be a name of "
                    f"letters, digits, _ . + - (at most 64, starting with a letter or digit): "
                    f"it names members and cells of the family summary")
        axes.append([(f"{group}-{_label_value(str(o))}", dict(keys), {group: str(o)}, f"{group}={o}")
                     for o, keys in opts.items()])
    if not axes:
        bad("variations: a family needs at least one variation (or options)")
    count = math.prod(len(a) for a in axes)  # before any member is built
    if count > MAX_FAMILY_MEMBERS:
        bad(f"variations: {count} members (the product of "
            f"{' x '.join(str(len(a)) for a in axes)} values and options): at most "
            f"{MAX_FAMILY_MEMBERS} per family, each is a whole chart (docs/limits.md); split "
            f"the family")
    members = []
    for combo in itertools.product(*axes):
        label = "_".join(part for part, _, _, _ in combo)
        values = {k: v for _, _, cols, _ in combo for k, v in cols.items()}
        cfg_data = copy.deepcopy(base)
        for keys in [fixed] + [k for _, k, _, _ in combo]:
            for key, value in keys.items():
                try:
                    set_key(cfg_data, str(key), copy.deepcopy(value))
                except ValueError as exc:
                    bad(f"member {label}: {exc}")
        if isinstance(cfg_data.get("name"), str):
            cfg_data["name"] = f"{cfg_data['name']} ({', '.join(t for *_, t in combo)})"
        try:
            cfg = parse_config(cfg_data)
        except ConfigError as exc:
            raise ConfigError([f"member {label}: {p}" for p in exc.problems], source) from None
        members.append(Member(label, values, cfg))
    if len({m.label for m in members}) != len(members):
        bad("variations: two members get the same name; give distinct values")
    return name, members


def _leaf(key: str) -> str:
    """The member-name part of a key path: its last name, with a trailing item index as _i
    (``boom.stations[1]`` -> ``stations_1``): member names are folder names."""
    m = re.search(r"([A-Za-z_]\w*)((?:\[\d+\])*)$", key)
    name, idx = (m.group(1), m.group(2)) if m else ("value", "")
    return name + "".join(f"_{i}" for i in re.findall(r"\d+", idx))


def read_base(base_ref, base_dir: Path, bad) -> dict:
    """The base crane's mapping, confined to the family file's folder (docs/limits.md): a
    relative path without '..', resolving (links followed) inside that folder, a regular file
    holding a crane description. Problems never show the file's content."""
    if not isinstance(base_ref, str) or not base_ref.strip():
        bad(f"base: {str(base_ref)[:80]!r}: must be the path of a crane YAML, relative to the "
            f"family file")
    ref = Path(base_ref)
    if ref.is_absolute() or base_ref.startswith("~") or ".." in ref.parts:
        bad(f"base: {base_ref[:200]!r}: must be a path relative to the family file's folder, "
            f"without '..' (an absolute path or one outside that folder is refused)")
    folder = Path(base_dir).resolve()
    path = (folder / ref)
    try:
        real = path.resolve(strict=True)
    except (OSError, RuntimeError):
        bad(f"base: {base_ref[:200]!r}: no such file next to the family file")
    if folder != real and folder not in real.parents:
        bad(f"base: {base_ref[:200]!r}: resolves (through a link) outside the family file's "
            f"folder; the base must lie in it")
    if not real.is_file():
        bad(f"base: {base_ref[:200]!r}: not a regular file")
    try:
        base, _ = read_yaml(real)
    except ConfigError as exc:
        where = re.search(r"at line \d+(, column \d+)?", exc.problems[0])
        bad(f"base: {base_ref[:200]!r}: is not a crane description (not readable as YAML"
            f"{' ' + where.group(0) if where else ''})")
    if not isinstance(base, dict) or not {"name", "boom", "chart"} & set(map(str, base)):
        bad(f"base: {base_ref[:200]!r}: is not a crane description (no crane keys at the "
            f"top level)")
    if is_family(base):
        bad(f"base: {base_ref[:200]!r}: is itself a family file; the base must be one crane")
    return base


def load_family(path) -> tuple[str, list[Member]]:
    data, source = read_yaml(path)
    return expand_family(data, source, Path(path).parent)


def sweep_inputs(paths) -> list[SweepInput]:
    """Cranes for ``sweep``: a plain config is one input, a family file one per member."""
    out = []
    for path in paths:
        if path is not None:  # a family file whatever its suffix (one reader: validate's)
            try:
                data, _ = read_yaml(path)
            except ConfigError:
                data = None  # reported by the plain loader below
            if is_family(data):
                try:
                    fam, members = load_family(path)
                except ConfigError as exc:
                    out.append(SweepInput(config_name(path), path, None, error=exc))
                    continue
                out += [SweepInput(f"{fam}/{m.label}", path, (lambda c=m.cfg: c), fam, m.values)
                        for m in members]
                continue
        out.append(SweepInput(config_name(path), path, (lambda p=path: load_config(p))))
    return out


WIND_KEY = "wind.speed_m_s"


def with_wind_speed(cfg, speed_m_s: float):
    """The config at another in-service wind speed (``--wind``), checked as the config is; the
    wind section's areas and drag coefficients stay (docs/load_cases.md §1)."""
    if getattr(cfg, "wind", None) is None:
        raise ConfigError([f"--wind: {speed_m_s:g}: the config has no wind section (the load's "
                           f"area and the drag coefficients; docs/load_cases.md)"])
    data = cfg.model_dump(mode="json")
    data["wind"]["speed_m_s"] = speed_m_s
    try:
        return parse_config(data)
    except ConfigError as exc:
        raise ConfigError([f"--wind (overrides {p})" if p.startswith("wind.") else p
                           for p in exc.problems]) from None


def wind_inputs(inputs: list[SweepInput], speeds) -> list[SweepInput]:
    """``sweep --wind v1,v2,...``: every crane once per wind speed, as the members of a family
    ``<name>-wind`` (or ``<family>-wind``), named ``wind_speed_m_s-<v>``; the family summary
    compares them and gives the envelope over the speeds (:mod:`~flexcrane_cli.io.family_summary`)."""
    out = []
    for inp in inputs:
        if inp.error is not None:
            out.append(inp)
            continue
        fam = f"{inp.family or inp.name}-wind"
        member = inp.name.split("/", 1)[1] + "_" if inp.family is not None else ""
        for v in speeds:
            label = f"{member}wind_speed_m_s-{_label_value(float(v))}"
            out.append(SweepInput(f"{fam}/{label}", inp.path,
                                  (lambda i=inp, v=float(v): with_wind_speed(i.load(), v)), fam,
                                  {**inp.values, WIND_KEY: float(v)}))
    return out


def load_any(path, data: bytes | None = None) -> list[tuple[str, object]]:
    """(name, config) of a crane file or of every member of a family file, whatever the
    file's suffix: the one reader of every command (``validate``, ``sweep``'s inputs, the
    single-crane commands through ``api.load_crane``). Each name is its output folder name
    (``<family>/<member>`` for a member), checked as ``sweep`` checks it. ``data``: the file's
    bytes, read once by the caller."""
    mapping, source = read_yaml_data(path, data)
    if is_family(mapping):
        fam, members = expand_family(mapping, source, Path(path).parent)
        out = [(f"{fam}/{m.label}", m.cfg) for m in members]
    else:
        out = [(config_name(path), parse_config(mapping, source))]  # the file is read once
    for name, _ in out:
        for part in name.split("/"):
            check_output_name(part, source)
    return out
