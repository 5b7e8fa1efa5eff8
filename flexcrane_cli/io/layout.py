"""Text that fits its figure, and the provenance stamp every figure carries (docs/figures.md).

A title longer than its figure is cut off on both sides when the PNG is written (matplotlib
centres it and crops nothing back in): :func:`wrap_to_width` breaks a text into lines no wider
than a given width, measured with the Agg renderer's font metrics (the ones the PNG is drawn
with), not estimated from a character count. :func:`stamp` writes one small line in a strip
at the bottom of a figure: what made it (rigid or flexible boom, boom theory, config file and
the first characters of its SHA-256, flexcrane version), so a figure separated from its folder
still says where it came from.
"""
from __future__ import annotations

import re
import textwrap
from functools import lru_cache
from typing import Any, Mapping

from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.font_manager import FontProperties

from .._version import __version__

_DPI = 72.0  # points = pixels: widths come out in points
STAMP_FONTSIZE = 6.5
STAMP_COLOR = "0.4"
#: Height of one line of text relative to its font size (matplotlib's default line spacing
#: is 1.2 of the font size, plus the descent).
LINE_HEIGHT = 1.45


@lru_cache(maxsize=1)
def _renderer() -> RendererAgg:
    return RendererAgg(10, 10, _DPI)


def text_width_in(text: str, fontsize: float, weight: str = "normal") -> float:
    """Width in inches of the widest line of ``text`` at ``fontsize`` points."""
    prop = FontProperties(size=fontsize, weight=weight)
    r = _renderer()
    return max((r.get_text_width_height_descent(line, prop, ismath=False)[0]
                for line in text.split("\n") if line), default=0.0) / _DPI


def wrap_to_width(text: str, width_in: float, fontsize: float, weight: str = "normal") -> str:
    """``text`` with each of its lines broken at spaces so that no line is wider than
    ``width_in`` inches; a single word wider than that (a member or file name such as
    ``counterweight_N-0_outriggers-extended``) is broken after its ``_`` and ``-``, and stays
    whole if it has none."""
    out = []
    for line in text.split("\n"):
        if text_width_in(line, fontsize, weight) <= width_in:
            out.append(line)
            continue
        chars = len(line)
        while chars > 8:
            chars = int(chars * 0.92)
            wrapped = textwrap.fill(line, chars, break_long_words=False, break_on_hyphens=False)
            if text_width_in(wrapped, fontsize, weight) <= width_in:
                break
        out += [_break_word(part, width_in, fontsize, weight)
                if " " not in part and text_width_in(part, fontsize, weight) > width_in else part
                for part in wrapped.split("\n")]
    return "\n".join(out)


def _break_word(word: str, width_in: float, fontsize: float, weight: str) -> str:
    """``word`` broken after its ``_`` and ``-`` into lines no wider than ``width_in`` where the
    pieces allow (a piece wider than that stays whole)."""
    lines, current = [], ""
    for piece in re.findall(r"[^_-]+[_-]*|[_-]+", word):
        if current and text_width_in(current + piece, fontsize, weight) > width_in:
            lines.append(current)
            current = piece
        else:
            current += piece
    return "\n".join(lines + [current])


def n_lines(text: str) -> int:
    return text.count("\n") + 1 if text else 0


def text_height_in(text: str, fontsize: float) -> float:
    """Height in inches of ``text`` (its lines) at ``fontsize`` points."""
    return n_lines(text) * LINE_HEIGHT * fontsize / 72.0


def stamp_text(meta: Mapping[str, Any]) -> str:
    """``flexible boom (second_order) · coles930.yaml sha256 1a2b3c4d · flexcrane 0.1.0``
    from the figure's ``meta``: ``rigid``, ``boom_theory``, ``config_name``,
    ``config_sha256``; the parts that are missing are left out."""
    parts = []
    if "rigid" in meta:
        boom = "rigid boom" if meta["rigid"] else "flexible boom"
        if meta.get("boom_theory") and not meta["rigid"]:
            boom += f" ({meta['boom_theory']})"
        parts.append(boom)
    config = meta.get("config_name")
    if config:
        sha = meta.get("config_sha256")
        parts.append(f"{config} sha256 {sha[:8]}" if sha else str(config))
    parts.append(f"flexcrane {__version__}")
    return "made by " + " · ".join(parts)


def _stamp_lines(meta: Mapping[str, Any], width_in: float) -> str:
    return wrap_to_width(stamp_text(meta), width_in - 0.2, STAMP_FONTSIZE)


def stamp_height_in(meta: Mapping[str, Any], width_in: float) -> float:
    """Height in inches of the stamp strip of a figure ``width_in`` wide."""
    return text_height_in(_stamp_lines(meta, width_in), STAMP_FONTSIZE) + 0.06


def stamp(fig, meta: Mapping[str, Any]) -> float:
    """Write the provenance stamp at the bottom left of ``fig``, wrapped to its width;
    returns the height in inches it takes. A figure with a constrained layout keeps its
    axes above the stamp; a figure laid out by hand must leave that height free."""
    width_in, height_in = fig.get_size_inches()
    text = _stamp_lines(meta, width_in)
    strip_in = stamp_height_in(meta, width_in)
    fig.text(0.08 / width_in, 0.03 / height_in, text, fontsize=STAMP_FONTSIZE, color=STAMP_COLOR,
             ha="left", va="bottom", gid="stamp")
    engine = fig.get_layout_engine()
    if engine is not None and hasattr(engine, "set") and "rect" in engine.get():
        engine.set(rect=(0.0, strip_in / height_in, 1.0, 1.0 - strip_in / height_in))
    return strip_in


def fit_suptitle(fig, title: str, fontsize: float = 12, **kwargs):
    """``fig.suptitle`` with the title wrapped to the figure's width."""
    width_in = fig.get_size_inches()[0]
    return fig.suptitle(wrap_to_width(title, width_in - 0.3, fontsize), fontsize=fontsize, **kwargs)


def provenance(config_path, config_sha256: str | None, rigid: bool, boom_theory: str | None) -> dict:
    """The stamp's ``meta`` of a run of the config at ``config_path`` (None: the built-in one)
    whose bytes hash to ``config_sha256``."""
    from pathlib import Path

    from ..config.reading import BUILTIN_NAME

    name = Path(str(config_path)).name if config_path is not None else f"built-in {BUILTIN_NAME}.yaml"
    return dict(rigid=bool(rigid), boom_theory=boom_theory, config_name=name,
                config_sha256=config_sha256)
