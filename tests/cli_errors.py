"""What a bad input must give on the command line (README, "Bad input"): exactly one
``error: <key or option>: <value>: <what is allowed>`` line, the exit code, no traceback."""
from __future__ import annotations


def error_lines(res) -> list[str]:
    """The ``error:`` lines of a :class:`typer.testing.Result`."""
    return [line for line in res.output.splitlines() if line.startswith("error:")]


def assert_one_line(res, code: int, *needles: str) -> str:
    """Exit code, exactly one 'error:' line holding every needle, no traceback; the line."""
    assert res.exit_code == code, res.output
    lines = error_lines(res)
    assert len(lines) == 1, res.output
    for n in needles:
        assert n in lines[0], res.output
    assert "Traceback" not in res.output and "internal error" not in res.output
    return lines[0]
