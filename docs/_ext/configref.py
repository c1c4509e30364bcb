"""Sphinx extension: the configuration reference page, generated from the configuration classes.

At ``builder-inited`` it writes ``configuration.md`` (generated, not committed): one section per TOML
table, in the order of the fields of :class:`mss_casadi.model.config.Config`, with each key's type and default
(from the dataclass fields), its range (read off the section's ``__post_init__``: the validators it calls
and the comparisons whose failure raises) and its meaning (the field's attribute docstring).
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
import sys
import textwrap
from pathlib import Path

from numpydoc.docscrape import NumpyDocString

from mss_casadi.model.config import Config, _toml_value

_RULES = {
    "positive": "> 0",
    "nonneg": ">= 0",
    "flag": "true or false",
    "number": "a finite number",
}
_NEGATE = {ast.Lt: ">=", ast.LtE: ">", ast.Gt: "<=", ast.GtE: "<", ast.Eq: "!=", ast.NotEq: "=="}
_SYMBOL = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">="}


def attribute_docstrings(cls) -> dict[str, str]:
    """``{field: docstring}`` of the string literals that follow the fields in the class body."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    out = {}
    for node, nxt in zip(body, body[1:]):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(nxt, ast.Expr)
            and isinstance(nxt.value, ast.Constant)
            and isinstance(nxt.value.value, str)
        ):
            out[node.target.id] = inspect.cleandoc(nxt.value.value)
    return out


class _Ranges(ast.NodeVisitor):
    """The ranges a section's ``__post_init__`` enforces, by key."""

    def __init__(self, section: str, namespace: dict):
        self.section, self.ns = section, namespace
        self.ranges: dict[str, list[str]] = {}
        self.bound: dict[str, str] = {}  # loop or local variable -> key
        self.alias: dict[str, str] = {}  # local variable -> key it was validated as

    def add(self, key: str | None, text: str) -> None:
        if key and text not in self.ranges.setdefault(key, []):
            self.ranges[key].append(text)

    def key(self, node) -> str | None:
        """The key a validator's name argument (``"vehicle.m0"``, ``f"vehicle.{n}"``) stands for."""
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            text = node.value
        elif isinstance(node, ast.JoinedStr):
            parts = []
            for v in node.values:
                if isinstance(v, ast.Constant):
                    parts.append(str(v.value))
                elif isinstance(v, ast.FormattedValue) and isinstance(v.value, ast.Name) and v.value.id in self.bound:
                    parts.append(self.bound[v.value.id])
                else:
                    return None
            text = "".join(parts)
        else:
            return None
        text = text.strip("|")
        prefix = self.section + "."
        return text[len(prefix) :] if text.startswith(prefix) else None

    def value(self, node) -> str | None:
        """A comparison operand as text: a constant, a module constant, or another key (``self.t_max``)."""
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "self":
            return node.attr
        try:
            v = eval(compile(ast.Expression(node), "<range>", "eval"), self.ns)  # noqa: S307 (our own source)
        except Exception:
            return None
        return f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else None

    def subject(self, node) -> str | None:
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "self":
            return node.attr
        if isinstance(node, ast.Name):
            return self.alias.get(node.id)
        return None

    def visit_For(self, node):
        names = node.iter.elts if isinstance(node.iter, ast.Tuple) else []
        if isinstance(node.target, ast.Name) and names and all(isinstance(e, ast.Constant) for e in names):
            for e in names:
                self.bound[node.target.id] = e.value
                for stmt in node.body:
                    self.visit(stmt)
            self.bound.pop(node.target.id, None)
        else:
            self.generic_visit(node)

    def visit_Assign(self, node):
        call = node.value
        if (
            len(node.targets) == 1
            and isinstance(node.targets[0], ast.Name)
            and isinstance(call, ast.Call)
            and call.args
        ):
            key = self.key(call.args[0])
            if key:
                self.alias[node.targets[0].id] = key
        self.generic_visit(node)

    def visit_If(self, node):
        test, negated = node.test, False
        if isinstance(test, ast.UnaryOp) and isinstance(test.op, ast.Not):
            test, negated = test.operand, True
        raises = any(isinstance(s, ast.Raise) for s in node.body)
        if raises and isinstance(test, ast.Compare):
            self._compare(test, negated)
        self.generic_visit(node)

    def _compare(self, test: ast.Compare, negated: bool) -> None:
        ops, items = test.ops, [test.left, *test.comparators]
        if len(ops) == 1 and isinstance(ops[0], ast.NotIn) and not negated:  # x not in CHOICES: raise
            key = self.subject(items[0])
            choices = self.ns.get(items[1].id) if isinstance(items[1], ast.Name) else None
            if key and isinstance(choices, tuple):
                self.add(key, "one of " + ", ".join(f'"{c}"' for c in choices))
        elif len(ops) == 1 and not negated:  # x >= bound: raise  ->  x < bound
            key, other = self.subject(items[0]), self.value(items[1])
            if key and other and type(ops[0]) in _NEGATE:
                self.add(key, f"{_NEGATE[type(ops[0])]} {other}")
        elif len(ops) == 2 and negated:  # not lo < x <= hi: raise  ->  in (lo, hi]
            key, lo, hi = self.subject(items[1]), self.value(items[0]), self.value(items[2])
            if key and lo and hi and all(type(o) in _SYMBOL for o in ops):
                left = "(" if isinstance(ops[0], ast.Lt) else "["
                right = ")" if isinstance(ops[1], ast.Lt) else "]"
                self.add(key, f"in {left}{lo}, {hi}{right}")

    def visit_Call(self, node):
        fn = node.func.id if isinstance(node.func, ast.Name) else None
        key = self.key(node.args[0]) if node.args else None
        if key and fn in _RULES:
            self.add(key, _RULES[fn])
        elif key and fn == "integer":
            lo = self.value(node.args[2]) if len(node.args) > 2 else "0"
            self.add(key, f"an integer >= {lo}")
        elif key and fn == "choice" and len(node.args) > 2:
            choices = self.ns.get(node.args[2].id) if isinstance(node.args[2], ast.Name) else None
            if isinstance(choices, tuple):
                self.add(key, "one of " + ", ".join(f'"{c}"' for c in choices))
        elif key and fn == "vector":
            n = node.args[2].value if len(node.args) > 2 and isinstance(node.args[2], ast.Constant) else None
            self.add(key, f"{n} numbers" if n else "one or more numbers")
        elif key and fn == "axis3":
            self.add(key, "a number > 0 or 3 numbers > 0 (x, y, z)")
        elif key and fn == "_plausible" and len(node.args) > 3:
            try:
                lo, hi = eval(compile(ast.Expression(node.args[2]), "<range>", "eval"), self.ns)  # noqa: S307
            except Exception:
                lo = hi = None
            unit = node.args[3].value if isinstance(node.args[3], ast.Constant) else ""
            norm = isinstance(node.args[0], ast.Constant) and node.args[0].value.startswith("||")
            if lo is not None:
                self.add(key, f"{'norm ' if norm else ''}in [{lo:g}, {hi:g}] {unit}".strip())
        self.generic_visit(node)


def section_ranges(cls, section: str) -> dict[str, list[str]]:
    """``{key: [range, ...]}`` that ``cls.__post_init__`` enforces."""
    post = cls.__dict__.get("__post_init__")
    if post is None:
        return {}
    tree = ast.parse(textwrap.dedent(inspect.getsource(post)))
    visitor = _Ranges(section, vars(sys.modules[cls.__module__]))
    visitor.visit(tree)
    for texts in visitor.ranges.values():  # "a finite number" says nothing beside a bound
        if len(texts) > 1 and _RULES["number"] in texts:
            texts.remove(_RULES["number"])
    return visitor.ranges


def _toml(value) -> str:
    """A default as TOML (the configuration's own writer, :func:`mss_casadi.model.config.config_to_toml`)."""
    return "not set" if value is None else f"`{_toml_value(value)}`"


_ROLE = re.compile(r":(?:py:)?(\w+):`([^`]+)`")


def markdown(text: str, module: str) -> str:
    """A reST docstring as one line of MyST Markdown for a table cell (a numeric constant shows its numbers)."""
    text = " ".join(text.split())
    text = _ROLE.sub(lambda m: _constant(m.group(1), m.group(2), module) or _link(m, module), text)
    text = text.replace("``", "`")
    return text.replace("|", "\\|")


def _link(m: re.Match, module: str) -> str:
    return f"{{py:{m.group(1)}}}`{_qualify(m.group(2), module)}`"


def _constant(role: str, target: str, module: str) -> str | None:
    """The numbers of a ``:data:`` constant that is a number or a tuple of numbers (e.g. ``10, 10000``), else None.

    A range written ``in [:data:`ISP_RANGE_S`]`` then reads ``in [10, 10000]`` on the page, not the constant's name.
    """
    if role != "data":
        return None
    path = _qualify(target, module).lstrip("~")
    owner, _, name = path.rpartition(".")
    value = getattr(sys.modules.get(owner), name, None)
    numbers = value if isinstance(value, tuple) else (value,)
    if not numbers or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in numbers):
        return None
    return ", ".join(f"{x:g}" for x in numbers)


def _qualify(target: str, module: str) -> str:
    """A role target made absolute (``~`` keeps the short title)."""
    tilde = target.startswith("~")
    target = target.lstrip("~")
    if "." not in target:
        return f"~{module}.{target}"
    return ("~" if tilde else "") + target


def _type(annotation) -> str:
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", str(annotation))
    return (
        text.replace(" | ", " or ")
        .replace("tuple[float, ...]", "list of float")
        .replace("tuple[float, float, float]", "3 floats")
    )


def _summary(cls) -> str:
    """A class's (or function's) docstring's summary and extended summary (its numpydoc sections are on its API entry)."""
    doc = NumpyDocString(inspect.getdoc(cls) or "")
    return " ".join([*doc["Summary"], *doc["Extended Summary"]])


def render() -> str:
    """The page: an introduction, then each TOML table with its keys."""
    lines = [
        "# Configuration reference",
        "",
        "Every table and key of a TOML configuration file (`mss-casadi simulate --config FILE.toml`,",
        "{py:func}`mss_casadi.model.config.load_config`), generated from the configuration classes when the docs",
        "are built: the type and default of each field, the range its section's validation enforces (a value",
        "outside is a {py:class}`~mss_casadi.errors.ConfigError` naming the value, the range and the fix) and",
        "the field's documentation. Missing tables and keys keep the defaults (the paper's values, Sec. 5.1);",
        "an unknown table or key is an error. A top-level `[laws]` table loads user laws",
        "({py:mod}`mss_casadi.laws.userlaws`).",
        "",
        "```toml",
        "[scenario]",
        "perturbation = true",
        "seed = 3",
        "",
        "[vehicle]",
        "thrust_min_n = 4650.0",
        "```",
        "",
    ]
    for table in dataclasses.fields(Config):
        cls = table.default_factory
        section = cls._section
        docs = attribute_docstrings(cls)
        ranges = section_ranges(cls, section)
        module = cls.__module__
        summary = markdown(_summary(cls), module)
        lines += [
            f"## `[{section}]`",
            "",
            f"{summary} ({{py:class}}`{module}.{cls.__name__}`)",
            "",
            "| key | type | default | range | meaning |",
            "|---|---|---|---|---|",
        ]
        for f in dataclasses.fields(cls):
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            rng = markdown("; ".join(ranges.get(f.name, [])), module) or "-"
            meaning = markdown(docs.get(f.name, ""), module) or "-"
            lines.append(f"| `{f.name}` | {_type(f.type)} | {_toml(default)} | {rng} | {meaning} |")
        if "from_dict" in cls.__dict__:  # the section reads its table its own way (e.g. a preset key)
            lines += ["", "Reading the table: " + markdown(_summary(cls.__dict__["from_dict"].__func__), module)]
        lines.append("")
    return "\n".join(lines)


def _on_builder_inited(app) -> None:
    path = Path(app.srcdir) / "configuration.md"
    text = render()
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def setup(app):
    app.connect("builder-inited", _on_builder_inited)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
