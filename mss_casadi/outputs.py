"""Output helpers shared by the studies and the command line: output folders and JSON-safe values."""

from __future__ import annotations

import math
from pathlib import Path

from mss_casadi.errors import ConfigError

__all__ = ["output_dir", "jsonable", "text_table", "DEFAULT_OUT"]

#: Where every study writes unless told otherwise.
DEFAULT_OUT = "results"


def output_dir(path: str | Path | None, default: str | Path = DEFAULT_OUT) -> Path:
    """The folder ``path`` (``default`` if None), created if needed.

    Parameters
    ----------
    path : str or pathlib.Path or None
        Output folder asked for (the ``--out`` option); None for ``default``.
    default : str or pathlib.Path, optional
        Folder used when ``path`` is None (default :data:`DEFAULT_OUT`, ``results``).

    Returns
    -------
    pathlib.Path
        The folder, created with its parents if needed.

    Raises
    ------
    ConfigError
        If the folder cannot be created (the operating system's reason is in the message).
    """
    out = Path(path if path is not None else default)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create output folder {str(out)!r}: {exc.strerror}; choose another --out") from None
    return out


def jsonable(x):
    """Recursively convert to JSON-safe values (non-finite floats become null).

    Parameters
    ----------
    x : object
        Value to convert: dicts (keys become strings), lists and tuples, numpy arrays
        and scalars (anything with ``tolist``) are converted recursively.

    Returns
    -------
    object
        The value with dicts, lists, strings, numbers and None only; NaN and
        infinities become None.
    """
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if hasattr(x, "tolist"):
        return jsonable(x.tolist())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _cells(line: str) -> list[str]:
    """The cells of a Markdown table row (``\\|`` is a bar inside a cell)."""
    parts, cell, i = [], "", 0
    body = line.strip()[1:-1] if line.strip().endswith("|") else line.strip()[1:]
    while i < len(body):
        if body.startswith("\\|", i):
            cell, i = cell + "|", i + 2
            continue
        if body[i] == "|":
            parts.append(cell.strip())
            cell = ""
        else:
            cell += body[i]
        i += 1
    return [*parts, cell.strip()]


def _aligned(rows: list[list[str]], transpose: bool) -> list[str]:
    if transpose:
        width = max(len(r) for r in rows)
        rows = [[r[k] if k < len(r) else "" for r in rows] for k in range(width)]
    widths = [max(len(r[k]) for r in rows if k < len(r)) for k in range(max(len(r) for r in rows))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    if not transpose:  # a rule under the header
        lines.insert(1, "  ".join("-" * w for w in widths))
    return lines


def text_table(markdown: str, *, transpose: bool = False) -> str:
    r"""``markdown`` with each pipe table as aligned plain-text columns, for a terminal or printed output.

    Parameters
    ----------
    markdown : str
        Markdown text; its pipe tables (a header row, a ``|---|`` rule, the rows) are converted, the other lines
        kept.
    transpose : bool, optional
        Put the header in the first column and each row in a column of its own (default False): a wide table of
        few rows (e.g. Tables 2 and 3: a column per law) reads down the page.

    Returns
    -------
    str
        The text.

    Examples
    --------
    >>> print(text_table("| law | fuel [kg] |\n|---|---|\n| OGL | 350.20 |\n| OTALG | 411.28 |"))
    law    fuel [kg]
    -----  ---------
    OGL    350.20
    OTALG  411.28
    """
    out: list[str] = []
    table: list[list[str]] = []
    for line in [*markdown.splitlines(), ""]:
        if line.lstrip().startswith("|"):
            cells = _cells(line)
            if not all(set(c) <= set("-: ") for c in cells):  # the rule under the header
                table.append(cells)
            continue
        if table:
            out += _aligned(table, transpose)
            table = []
        out.append(line)
    return "\n".join(out[:-1])
