"""What a new user reads (issue 26, item 13): the pages name every ``--json`` key, say why the first user-law example
hits the terrain, and print tables readably."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

from mss_casadi.integrate.results import Summary

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _paragraph(text: str, start: str) -> str:
    """The paragraph of ``text`` that contains ``start``, on one line."""
    return " ".join(next(p for p in text.split("\n\n") if start in p).split())


def test_getting_started_names_every_json_key_of_simulate():
    para = _paragraph((DOCS / "getting-started.md").read_text(), "`--json` prints `law`")
    named = set(re.findall(r"`(\w+)`", para))
    assert {f.name for f in dataclasses.fields(Summary)} <= named


def test_user_laws_says_why_the_first_example_hits_the_terrain():
    text = (DOCS / "user-laws.md").read_text()
    first = text.index("mss-casadi simulate --law examples/zem_zev.py:zem_zev --json")
    after = " ".join(text[first:].split("```", 2)[1].split())  # the text after the block of the three ways
    assert '"status": "terrain"' in after and "OGL" in after and "does not see the terrain" in after


def test_text_table_aligns_a_markdown_table():
    from mss_casadi.outputs import text_table

    md = "Table 2\n\n| law | fuel [kg] | outcomes |\n|---|---|---|\n| MSS-OTALG | 398.14 (45.24) | 8 landed |\n\nnote"
    assert text_table(md).splitlines() == [
        "Table 2",
        "",
        "law        fuel [kg]       outcomes",
        "---------  --------------  --------",
        "MSS-OTALG  398.14 (45.24)  8 landed",
        "",
        "note",
    ]
    assert text_table(md, transpose=True).splitlines()[2:5] == [
        "law        MSS-OTALG",
        "fuel [kg]  398.14 (45.24)",
        "outcomes   8 landed",
    ]
    assert text_table("| a \\| b | c |\n|---|---|\n| 1 | 2 |").splitlines()[0] == "a | b  c"


def test_gallery_monte_carlo_page_prints_no_markdown_table():
    """The gallery page printed the report's raw Markdown table; it prints it as aligned columns."""
    source = (DOCS / "gallery" / "plot_03_monte_carlo.py").read_text()
    prints = [ln.strip() for ln in source.splitlines() if ln.strip().startswith("print(")]
    assert prints and all(p.startswith("print(text_table(") for p in prints)
