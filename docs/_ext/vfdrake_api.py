"""The API reference, generated at build time from vfdrake's public names, and its checks.

- Writes ``api/generated/<name>.rst`` for every name in ``vfdrake.__all__`` and
  ``vfdrake.systems.__all__`` (autodoc of each), and ``api/generated/index.rst`` grouping them
  by layer, so that a name added to the package is in the reference without editing the docs.
- Warns (an error under ``-W``) when a public name, or a public method of a public class, has
  no docstring, or when a documented callable's parameter is missing from its ``Args:``.
- Resolves a cross-reference to a ``pydrake.*`` name (e.g. a type hint ``MultibodyPlant``) to
  its page of pydrake's online reference, by the pattern of its URLs (no network at build).
"""

import enum
import importlib
import inspect
import pathlib
import re

from docutils import nodes
from sphinx.util import logging

LOGGER = logging.getLogger(__name__)
PYDRAKE_URL = "https://drake.mit.edu/pydrake/{module}.html#{target}"
PACKAGES = ("vfdrake", "vfdrake.systems")
# layer (the first part of the defining module below vfdrake) -> the reference's heading
LAYERS = {
    "systems": "LeafSystems and the controller (vfdrake.systems)",
    "core": "Pure maths (vfdrake.core)",
    "config": "Configs (vfdrake.config): dataclasses with Args:, loaded from YAML",
    "robots": "Robots (vfdrake.robots)",
    "sim": "The simulated trial (vfdrake.sim)",
    "visualization": "Visualization (vfdrake.visualization)",
    "experiments": "Experiments (vfdrake.experiments)",
}


def public_names() -> list[tuple[str, str, object]]:
    """Returns ``(package, name, object)`` for every public name, in order, each once."""
    seen, names = set(), []
    for package in PACKAGES:
        module = importlib.import_module(package)
        for name in module.__all__:
            obj = getattr(module, name)
            if id(obj) not in seen:
                seen.add(id(obj))
                names.append((package, name, obj))
    return names


def layer_of(obj: object) -> str:
    """Returns the layer (``core``, ``systems``, ...) of the module that defines ``obj``."""
    module = getattr(obj, "__module__", "") or ""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else "core"


def directive_for(package: str, name: str, obj: object) -> str:
    """Returns the autodoc directive that documents ``package.name``."""
    target = f"{package}.{name}"
    if inspect.isclass(obj):
        extra = "   :members:\n   :undoc-members:\n" if issubclass(obj, enum.Enum) else (
            "   :members:\n")
        return f".. autoclass:: {target}\n{extra}   :show-inheritance:\n"
    if callable(obj):
        return f".. autofunction:: {target}\n"
    return f".. autodata:: {target}\n"


def write_pages(out: pathlib.Path) -> None:
    """Writes one page per public name and the grouped index into ``out``.

    Args:
        out: the folder of the generated pages (created; its old pages replaced).
    """
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.rst"):
        old.unlink()
    groups = {layer: [] for layer in LAYERS}
    for package, name, obj in public_names():
        groups[layer_of(obj)].append(name)
        title = f"{package}.{name}"
        (out / f"{name}.rst").write_text(
            f"{title}\n{'=' * len(title)}\n\n{directive_for(package, name, obj)}")
    lines = ["API reference", "=============", "",
             "Every public name of ``vfdrake`` and ``vfdrake.systems``, one page each. A "
             "LeafSystem's ports are drawn as pydrake's reference draws them; Drake's types "
             "link to pydrake's reference.", ""]
    for layer, names in groups.items():
        if names:
            lines += [LAYERS[layer], "-" * len(LAYERS[layer]), "", ".. toctree::",
                      "   :maxdepth: 1", ""] + [f"   {n}" for n in sorted(names)] + [""]
    (out / "index.rst").write_text("\n".join(lines))


def _parameters(obj) -> list[str]:
    """The parameter names a user passes to ``obj`` (none for a builtin signature)."""
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [p.name for p in signature.parameters.values()
            if p.name not in ("self", "cls") and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def docstring_gaps(name: str, obj: object) -> list[str]:
    """Returns what the reference misses of ``obj``: no summary, an argument not in ``Args:``.

    Args:
        name: the public name, for the messages.
        obj: the object.
    """
    gaps = []
    doc = inspect.getdoc(obj) or ""
    if not doc.strip():
        return [f"{name}: no docstring"]
    if inspect.isclass(obj) and issubclass(obj, enum.Enum):
        return gaps
    if inspect.isclass(obj) or inspect.isfunction(obj):
        text = doc + "\n" + (inspect.getdoc(obj.__init__) or "" if inspect.isclass(obj) else "")
        params = _parameters(obj)
        missing = [p for p in params if not re.search(rf"(?<![\w.]){re.escape(p)}\b", text)]
        if missing:
            gaps.append(f"{name}: Args: does not describe {', '.join(missing)}")
    if inspect.isclass(obj):
        for attr, member in vars(obj).items():
            if attr.startswith("_") or not inspect.isfunction(member):
                continue
            if not (inspect.getdoc(member) or "").strip():
                gaps.append(f"{name}.{attr}: no docstring")
    return gaps


def escape_bars(lines: list[str]) -> None:
    """Escapes ``|`` outside inline literals, in place: docstrings write ``|e_V|`` for a norm,
    which reST would read as a substitution.

    Args:
        lines: a docstring's lines, as autodoc passes them.
    """
    for i, line in enumerate(lines):
        parts = line.split("``")
        lines[i] = "``".join(part if k % 2 else part.replace("|", "\\|")
                             for k, part in enumerate(parts))


PORT_SECTIONS = ("Ports:", "Input ports:", "Output ports:")
_PORT_BULLET = re.compile(r"^(\s+)- ``([^`]+)``")


def unbullet_ports(lines: list[str]) -> None:
    """Rewrites ``- ``name`` (size): ...`` items of a port section as napoleon's ``name (size):
    ...`` fields, in place (conf.py reads these sections as Args:-style field lists).

    Args:
        lines: a docstring's lines, as autodoc passes them.
    """
    header = None  # indentation of the port section being read
    for i, line in enumerate(lines):
        indent = len(line) - len(line.lstrip())
        if line.strip() in PORT_SECTIONS:
            header = indent
        elif header is not None and line.strip() and indent <= header:
            header = None
        elif header is not None:
            lines[i] = _PORT_BULLET.sub(r"\1\2", line)


def _escape_bars(app, what, name, obj, options, lines):
    escape_bars(lines)
    unbullet_ports(lines)


def _check_docstrings(app):
    for _, name, obj in public_names():
        for gap in docstring_gaps(name, obj):
            LOGGER.warning("public name without its reference: %s", gap, type="vfdrake")


def _generate(app):
    write_pages(pathlib.Path(app.srcdir) / "api" / "generated")
    _check_docstrings(app)


def pydrake_url(target: str) -> str | None:
    """Returns the URL of ``target``'s entry in pydrake's reference, or None if not pydrake's.

    Args:
        target: a dotted name, e.g. ``pydrake.multibody.plant.MultibodyPlant``.
    """
    if not target.startswith("pydrake."):
        return None
    parts = target.split(".")
    for end in range(len(parts), 0, -1):  # the longest prefix that is a module is the page
        module = ".".join(parts[:end])
        try:
            importlib.import_module(module)
        except ImportError:
            continue
        return PYDRAKE_URL.format(module=module, target=target)
    return None


def _resolve_pydrake(app, env, node, contnode):
    url = pydrake_url(node.get("reftarget", ""))
    if url is None:
        return None
    reference = nodes.reference("", "", internal=False, refuri=url,
                                reftitle=f"{node['reftarget']} (pydrake)")
    reference += contnode
    return reference


def setup(app):
    """Connects the generator, the docstring check and the pydrake resolver."""
    app.connect("builder-inited", _generate)
    app.connect("missing-reference", _resolve_pydrake)
    app.connect("autodoc-process-docstring", _escape_bars, priority=100)  # before napoleon
    return {"parallel_read_safe": True, "parallel_write_safe": True}
