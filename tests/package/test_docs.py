"""The documentation site's generated pages (docs/_ext): the API reference covers every module, and the
configuration reference lists every key with a range that the configuration really enforces."""

from __future__ import annotations

import dataclasses
import re
import sys
from pathlib import Path

import pytest

pytest.importorskip("sphinx")
pytest.importorskip("numpydoc")

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "docs" / "_ext"))

import apiref  # noqa: E402
import configref  # noqa: E402
import repofiles  # noqa: E402

from mss_casadi.errors import ConfigError  # noqa: E402
from mss_casadi.model.config import Config  # noqa: E402


def test_every_module_is_in_one_layer_of_the_api_reference():
    missing = [m for m in apiref.package_modules() if apiref._layer_of(m) is None]
    assert missing == []
    assert apiref._layer_of("mss_casadi.lcvx.formulation") == "reference"
    assert apiref._layer_of("mss_casadi") == "package"


def test_api_page_documents_what_a_module_defines_and_links_its_reexports():
    modules = apiref.package_modules()
    defined = {m: apiref._top_level_names(__import__(m, fromlist=["_"])) for m in modules}
    config = "\n".join(apiref.module_rst("mss_casadi.model.config", defined))
    assert ".. autoclass:: mss_casadi.model.config.Vehicle" in config
    assert ".. autodata:: mss_casadi.model.config.M0_RANGE_KG" in config
    package = "\n".join(apiref.module_rst("mss_casadi", defined))
    assert ":py:obj:`~mss_casadi.model.config.Config`" in package  # a re-export links to its definition
    assert ".. autoclass:: mss_casadi.Config" not in package


def _rows() -> dict[tuple[str, str], list[str]]:
    """(table, key) -> the cells of its row on the generated page."""
    rows, table = {}, None
    for line in configref.render().splitlines():
        if m := re.match(r"## `\[(\w+)\]`", line):
            table = m.group(1)
        elif line.startswith("| `") and table:
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            rows[(table, cells[0].strip("`"))] = cells
    return rows


def test_configuration_page_has_every_key_with_its_default():
    rows = _rows()
    for table in dataclasses.fields(Config):
        cls = table.default_factory
        for f in dataclasses.fields(cls):
            assert (table.name, f.name) in rows, (table.name, f.name)
    assert rows[("vehicle", "m0")][2] == "`1905.0`"
    assert rows[("barrier", "delta")][2] == "not set"
    assert rows[("vehicle", "pointing_max_deg")][3].endswith("in (0, 180]")
    assert rows[("scenario", "seed")][3] == "an integer >= 0"
    assert rows[("barrier", "vertical_rule")][3] == 'one of "gated", "footprint"'
    assert rows[("vehicle", "thrust_min_n")][3] == ">= 0; < t_max"
    assert "drawn once per run" in rows[("navigation", "position_bias_sd_m")][4]


def _violations(rng: str) -> list[float | str]:
    """Values just outside a stated range."""
    out = []
    for part in rng.split("; "):
        if part == "> 0":
            out.append(0.0)
        elif part == ">= 0":
            out.append(-1.0)
        elif m := re.fullmatch(r"in ([(\[])(\S+), (\S+)([)\]])(?: \S+)?", part):
            lo, hi = float(m.group(2)), float(m.group(3))
            out.append(lo if m.group(1) == "(" else lo - abs(lo) * 0.5 - 1)
            out.append(hi if m.group(4) == ")" else hi * 2 + 1)
        elif part.startswith("one of"):
            out.append("no-such-choice")
    return out


def test_every_stated_range_is_enforced():
    """A value just outside each range the page states is refused by the section (the page reads the
    ranges off the code; this checks that what it read is what the code does)."""
    checked = 0
    for (table, key), cells in _rows().items():
        cls = dict((f.name, f.default_factory) for f in dataclasses.fields(Config))[table]
        for bad in _violations(cells[3].replace("\\", "")):
            with pytest.raises(ConfigError):
                cls(**{key: bad})
            checked += 1
    assert checked > 40


def test_plain_bars_in_docstrings_are_escaped_outside_literals():
    assert repofiles.escape_bars("|x|, |y| <= 3000 m") == r"\|x\|, \|y\| <= 3000 m"
    assert repofiles.escape_bars("``|v|`` and :math:`|v|`") == "``|v|`` and :math:`|v|`"
    assert repofiles.escape_bars("+---+---+") == "+---+---+"


def test_a_range_constant_shows_its_numbers():
    """Issue 26, item 13: ``in [:data:`ISP_RANGE_S`]`` reads ``in [10, 10000]`` on the page, not the constant's name."""
    from mss_casadi.model.config import ISP_RANGE_S, M0_RANGE_KG, MAX_DISTANCE_M

    rows = _rows()
    page = configref.render()
    assert "ISP_RANGE_S" not in page and "M0_RANGE_KG" not in page and "MAX_DISTANCE_M" not in page
    assert f"in [{ISP_RANGE_S[0]:g}, {ISP_RANGE_S[1]:g}]" in rows[("vehicle", "isp")][4]
    assert f"in [{M0_RANGE_KG[0]:g}, {M0_RANGE_KG[1]:g}]" in rows[("vehicle", "m0")][4]
    assert f"{MAX_DISTANCE_M:g}" in rows[("scenario", "r0")][4]
