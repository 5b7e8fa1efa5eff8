"""Reading a crane description: the file's bytes (size-limited, read once), YAML syntax errors
with line numbers, duplicate keys rejected, and the validation of the mapping into a
:class:`~.description.CraneConfig` (:func:`parse_config`, :func:`load_config`)."""
from __future__ import annotations

import os
import re
import stat
from importlib import resources
from pathlib import Path

import yaml
from pydantic import ValidationError

from .description import CraneConfig
from .messages import ConfigError, _one_line, _show

BUILTIN_NAME = "coles930"
#: A crane description larger than this is refused before it is read (docs/robustness.md, "Limits").
MAX_CONFIG_BYTES = 1 << 20


def parse_config(data: dict, source: str = "") -> CraneConfig:
    """Validate a mapping into a :class:`CraneConfig`, raising :class:`ConfigError`."""
    if not isinstance(data, dict):
        if data is None:
            problem = "the file is empty"
        else:
            problem = f"{_show(data)}: not a mapping"
        raise ConfigError([f"top level: {problem}; expected a mapping with the keys "
                           f"{', '.join(CraneConfig.model_fields)}"], source)
    try:
        return CraneConfig.model_validate(data)
    except ValidationError as err:
        from .validation_errors import format_validation_error

        raise ConfigError(format_validation_error(err), source) from None
    except RecursionError:
        raise ConfigError(["top level: the data is nested too deeply"], source) from None


# --------------------------------------------------------------------------------------------
# YAML reading: syntax errors with line numbers, duplicate keys rejected
# --------------------------------------------------------------------------------------------
_MERGE_TAG = "tag:yaml.org,2002:merge"


def _duplicate_keys(loader: yaml.SafeLoader, node, path: str = "") -> list[str]:
    """'key.path: duplicate key at line N (first at line M)' for every repeated mapping key."""
    out: list[str] = []
    stack = [(node, path)]
    seen_nodes: set[int] = set()
    while stack:
        nd, p = stack.pop()
        if id(nd) in seen_nodes:  # aliases
            continue
        seen_nodes.add(id(nd))
        if isinstance(nd, yaml.MappingNode):
            first: dict = {}
            for k, v in nd.value:
                if not isinstance(k, yaml.ScalarNode) or k.tag == _MERGE_TAG:
                    continue
                try:
                    key = loader.construct_object(k)
                    hash(key)
                except Exception:
                    key = k.value
                name = str(key)
                sub = (f"{p}.{name}" if p else name) if name.isidentifier() else f"{p}[{name}]"
                if key in first:
                    out.append(f"{sub}: duplicate key at line {k.start_mark.line + 1} (first "
                               f"given at line {first[key] + 1}); give each key once")
                else:
                    first[key] = k.start_mark.line
                stack.append((v, sub))
        elif isinstance(nd, yaml.SequenceNode):
            for i, v in enumerate(nd.value):
                stack.append((v, f"{p}[{i}]"))
    return sorted(out, key=lambda s: int(re.search(r"at line (\d+)", s).group(1)))


_YAML_HINTS = (
    ("expected <block end>", "check the indentation: keys of one mapping must line up"),
    ("mapping values are not allowed", "a second ':' on the line, or wrong indentation; "
                                       "quote text that contains ': '"),
    ("could not find expected ':'", "a key without ':', or wrong indentation"),
    ("found unhashable key", "a list or mapping cannot be a key"),
)


def _yaml_problem(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    problem = getattr(exc, "problem", None) or (str(exc).splitlines() or ["invalid YAML"])[0]
    if "\\t" in repr(problem) and "cannot start any token" in problem:
        problem = "a tab character; indent with spaces"
    context = getattr(exc, "context", None)
    cmark = getattr(exc, "context_mark", None)
    if context:
        at_line = (f" at line {cmark.line + 1}"
                   if cmark is not None and (mark is None or cmark.line != mark.line) else "")
        if problem.startswith("but "):
            problem = f"{context}{at_line}, {problem}"
        else:
            problem += f" ({context}{at_line})"
    for needle, hint in _YAML_HINTS:
        if needle in problem:
            problem += f"; {hint}"
            break
    return _one_line(f"YAML syntax error{where}: {problem}")


def _load_yaml_text(text: str, source: str):
    """The document of ``text``: parsed by libyaml when PyYAML has it (7× faster, a third of
    ``validate``'s former parse time), the same nodes and marks; any failure there is parsed
    again by the pure-Python parser, whose messages are the ones quoted (docs/robustness.md).
    libyaml accepts a tab after "key:", which PyYAML refuses: text with a tab takes the
    pure-Python parser, so both accept the same files."""
    fast = getattr(yaml, "CSafeLoader", None)
    if fast is not None and "\t" not in text:
        loader = None
        try:
            loader = fast(text)
            node = loader.get_single_node()
            dups = _duplicate_keys(loader, node) if node is not None else None
            if not dups:
                return None if node is None else loader.construct_document(node)
        except Exception:  # reworded below
            pass
        finally:
            if loader is not None:
                loader.dispose()
    return _load_yaml_text_python(text, source)


def _load_yaml_text_python(text: str, source: str):
    loader = None
    try:
        loader = yaml.SafeLoader(text)
        node = loader.get_single_node()
        if node is None:
            return None
        dups = _duplicate_keys(loader, node)
        if dups:
            raise ConfigError(dups, source)
        return loader.construct_document(node)
    except yaml.reader.ReaderError as exc:  # no mark: a character that YAML does not allow
        pos = exc.position if isinstance(exc.position, int) else 0
        line = text.count("\n", 0, pos) + 1
        col = pos - (text.rfind("\n", 0, pos) + 1) + 1
        raise ConfigError([f"YAML syntax error at line {line}, column {col}: character "
                           f"#x{exc.character:04x} is not allowed in YAML"
                           if isinstance(exc.character, int) else
                           f"YAML syntax error at line {line}, column {col}: {_one_line(exc.reason)}"],
                          source) from None
    except yaml.YAMLError as exc:
        raise ConfigError([_yaml_problem(exc)], source) from None
    except RecursionError:
        raise ConfigError(["YAML syntax error: the document is nested too deeply"], source) from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer of 5000 digits
        raise ConfigError([f"YAML value cannot be read: {_one_line(str(exc))[:120]}"], source) from None
    finally:
        if loader is not None:
            loader.dispose()


def read_yaml(path: Path | str | None) -> tuple[dict, str]:
    """The raw mapping of a config file (or of the built-in COLES 930 when ``path`` is None)."""
    if path is None:
        text = resources.files("flexcrane_cli.data").joinpath(f"{BUILTIN_NAME}.yaml").read_text()
        source = f"<built-in {BUILTIN_NAME}>"
    else:
        path = Path(path)
        source = str(path)
        try:
            text = read_config_bytes(path).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ConfigError([f"cannot read the config file: not UTF-8 text (byte "
                               f"{exc.object[exc.start]:#04x} at offset {exc.start})"],
                              source) from None
        except OSError as exc:
            raise ConfigError([f"cannot read the config file: {exc.strerror or exc}"],
                              source) from None
    return _load_yaml_text(text, source), source


def read_config_bytes(path: Path | str | None) -> bytes:
    """The bytes of a config file (the built-in one for None): a regular file only (a FIFO,
    device or directory is refused without blocking), refused above MAX_CONFIG_BYTES before
    it is read."""
    if path is None:
        return resources.files("flexcrane_cli.data").joinpath(f"{BUILTIN_NAME}.yaml").read_bytes()
    path = Path(path)
    try:  # non-blocking, type checked on the open file: a FIFO or a device never hangs a run
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
        try:
            st = os.fstat(fd)
            if not stat.S_ISREG(st.st_mode):
                kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO (named pipe)"
                        if stat.S_ISFIFO(st.st_mode) else "a device or special file")
                raise ConfigError([f"cannot read the config file: it is {kind}; a crane "
                                   f"description must be a regular file"], str(path))
            if st.st_size > MAX_CONFIG_BYTES:
                raise ConfigError([f"the file has {st.st_size} bytes: at most {MAX_CONFIG_BYTES} "
                                   f"bytes are allowed for a crane description"], str(path))
            with os.fdopen(os.dup(fd), "rb") as f:
                data = f.read(MAX_CONFIG_BYTES + 1)
        finally:
            os.close(fd)
    except OSError as exc:
        raise ConfigError([f"cannot read the config file: {exc.strerror or exc}"], str(path)) from None
    if len(data) > MAX_CONFIG_BYTES:  # a device or pipe without a size
        raise ConfigError([f"the file has more than {MAX_CONFIG_BYTES} bytes: at most "
                           f"{MAX_CONFIG_BYTES} are allowed for a crane description"], str(path))
    return data


def read_yaml_data(path: Path | str | None, data: bytes | None = None) -> tuple[dict, str]:
    """:func:`read_yaml`, or with ``data`` (the file's bytes, read once by the caller) the
    mapping of those bytes: the file is not read again."""
    if data is None:
        return read_yaml(path)
    source = str(path) if path is not None else f"<built-in {BUILTIN_NAME}>"
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError([f"cannot read the config file: not UTF-8 text (byte "
                           f"{exc.object[exc.start]:#04x} at offset {exc.start})"], source) from None
    return _load_yaml_text(text, source), source


def load_config(path: Path | str | None = None, data: bytes | None = None) -> CraneConfig:
    """Load and validate a crane description; ``None`` gives the built-in COLES 930. With
    ``data`` (the file's bytes, read once by the caller) the file is not read again."""
    return parse_config(*read_yaml_data(path, data))


_SAFE_NAME_RE = re.compile(r"^\w[\w.+-]*$")


def config_name(path: Path | str | None) -> str:
    return BUILTIN_NAME if path is None else Path(path).stem


#: Bytes of an output folder name (a config file's name, a family member's): the file
#: system allows 255, the staging folders add a prefix and a suffix of 26.
MAX_OUTPUT_NAME_BYTES = 200


def check_output_name(name: str, path) -> None:
    """The output folder named after a config file (or a family member) must be a plain
    folder name inside --out, short enough for the file system with the staging prefixes."""
    if not _SAFE_NAME_RE.match(name) or name in (".", ".."):
        raise ConfigError([f"the file name gives the output folder name {name!r}, which is not a "
                           f"plain folder name: rename the file (letters, digits, '_', '-', '.', "
                           f"'+', not starting with '.' or '-')"], str(path))
    if len(name.encode()) > MAX_OUTPUT_NAME_BYTES:
        raise ConfigError([f"the output folder name {name[:40]!r}... has {len(name.encode())} "
                           f"bytes: at most {MAX_OUTPUT_NAME_BYTES} (shorter file, variation or "
                           f"option names; docs/limits.md)"], str(path))
