"""The reference of every scenario and sweep key, generated from the configs' ``Args:``.

At build time, walks ``vfdrake.Scenario`` (and ``vfdrake.SweepConfig``) field by field, nested
configs included, and writes ``reference/generated/scenario_keys.rst``: each dotted key, its
type, its default and the sentence of its dataclass's ``Args:``. A key added to a config is in
the reference at the next build; one without a sentence in ``Args:`` fails the build.
"""

import dataclasses
import inspect
import pathlib
import re
import typing

from sphinx.util import logging

LOGGER = logging.getLogger(__name__)
_ARG = re.compile(r"^(\w+)(?: \([^)]*\))?: ?(.*)$")


def parse_args(cls: type) -> dict[str, str]:
    """Returns ``{field: description}`` from the ``Args:`` section of ``cls``'s docstring.

    Args:
        cls: a class with a Google-style docstring.
    """
    lines = (inspect.getdoc(cls) or "").splitlines()
    try:
        start = lines.index("Args:") + 1
    except ValueError:
        return {}
    described, name = {}, None
    for line in lines[start:]:
        if line and not line.startswith(" "):
            break  # the next section
        match = _ARG.match(line[4:]) if line.startswith("    ") and line[4] != " " else None
        if match:
            name = match.group(1)
            described[name] = match.group(2)
        elif name and line.strip():
            described[name] += " " + line.strip()
    return described


def _config_of(annotation) -> type | None:
    """The dataclass a field holds (itself, or a list's items), or None for a plain value."""
    if dataclasses.is_dataclass(annotation):
        return annotation
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) is list and args and dataclasses.is_dataclass(args[0]):
        return args[0]
    return None


def _type_name(annotation) -> str:
    if isinstance(annotation, type) and not typing.get_args(annotation):
        return annotation.__name__
    return str(annotation).replace("typing.", "")


def _default(field) -> str:
    if field.default is not dataclasses.MISSING:
        return repr(field.default)
    if field.default_factory is not dataclasses.MISSING:
        value = field.default_factory()
        return "" if dataclasses.is_dataclass(value) else repr(value)
    return ""


def rows(cls: type, prefix: str = "", seen: tuple = ()) -> list[tuple[str, str, str, str]]:
    """Returns ``(key, type, default, description)`` for every key of ``cls``, nested too.

    Args:
        cls: a config dataclass.
        prefix: the dotted path of ``cls`` in the file (``""`` at the top).
        seen: the classes being walked (a config that holds itself is not walked again).
    """
    described = parse_args(cls)
    hints = typing.get_type_hints(cls)
    out = []
    for field in dataclasses.fields(cls):
        key = f"{prefix}{field.name}"
        if field.name not in described:
            LOGGER.warning("scenario key without a sentence in %s's Args: %s",
                           cls.__name__, key, type="vfdrake")
        annotation = hints[field.name]
        out.append((key, _type_name(annotation), _default(field),
                    described.get(field.name, "")))
        nested = _config_of(annotation)
        if nested is not None and nested not in seen:
            item = "[i]" if typing.get_origin(annotation) is list else ""
            out += rows(nested, f"{key}{item}.", seen + (cls,))
    return out


def _escape(text: str) -> str:
    """``|`` and ``*`` escaped outside inline literals (the docstrings' plain-text norms)."""
    parts = text.split("``")
    return "``".join(part if k % 2 else part.replace("|", "\\|").replace("*", "\\*")
                     for k, part in enumerate(parts))


def table(title: str, cls: type, intro: str) -> str:
    """Returns one reST section: a list-table of ``cls``'s keys."""
    lines = [title, "-" * len(title), "", intro, "", ".. list-table::", "   :header-rows: 1",
             "   :widths: 25 15 15 45", "", "   * - key", "     - type", "     - default",
             "     - meaning (from the config's ``Args:``)"]
    for key, kind, default, text in rows(cls):
        lines += [f"   * - ``{key}``", f"     - ``{kind}``",
                  f"     - ``{default}``" if default else "     -", f"     - {_escape(text)}"]
    return "\n".join(lines) + "\n\n"


def write_reference(path: pathlib.Path) -> None:
    """Writes the reference page of every scenario and sweep key.

    Args:
        path: the ``.rst`` file to write (its folder is created).
    """
    from vfdrake import Scenario, SweepConfig

    path.parent.mkdir(parents=True, exist_ok=True)
    text = ("Scenario and sweep keys\n=======================\n\n"
            "Generated when the site builds from the ``Args:`` of the config dataclasses "
            "(``vfdrake.Scenario`` and the configs it holds; ``vfdrake.SweepConfig``), so it "
            "says what the loader checks. SI units; ``[i]`` is an item of a list. Every key "
            "is optional: a missing key keeps its default.\n\n")
    text += table("Scenario: ``models/scenarios/*.yaml``", Scenario,
                  "A scenario file: one simulated trial. ``vfdrake run FILE_OR_NAME``.")
    text += table("Sweep: ``models/sweeps/*.yaml``", SweepConfig,
                  "A sweep file: variants of a base scenario. ``vfdrake sweep FILE_OR_NAME``.")
    path.write_text(text)


def setup(app):
    """Writes the reference when the builder starts, before the sources are read."""
    app.connect("builder-inited", lambda app: write_reference(
        pathlib.Path(app.srcdir) / "reference" / "generated" / "scenario_keys.rst"))
    return {"parallel_read_safe": True, "parallel_write_safe": True}
