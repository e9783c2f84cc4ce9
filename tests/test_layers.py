"""The package's structure: imports flow one way down the layers the Layout guide
lists, and no module imports itself back through others (imports inside functions count)."""

import ast
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "vfdrake"


def _module_name(path):
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(path): path for path in PACKAGE.rglob("*.py")}


def readme_layers():
    """The layers, top to bottom, as module-name prefixes: the ``vfdrake...`` entries that
    start the lines of the first code block of the guide docs/guides/layout.md."""
    text = (ROOT / "docs" / "guides" / "layout.md").read_text()
    block = text.split("```", 2)[1]
    layers = []
    for line in block.splitlines():
        match = re.match(r"(vfdrake/\S+(?:,\s+vfdrake/\S+)*)", line)
        if match:
            names = [name.strip() for name in match.group(1).split(",")]
            layers.append([name.removesuffix(".py").removesuffix("/__init__").rstrip("/")
                           .replace("/", ".") for name in names])
    return layers


LAYERS = readme_layers()


def layer_of(module):
    """Index of the layer ``module`` belongs to (the longest matching prefix)."""
    best = None
    for index, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if module == prefix or module.startswith(prefix + "."):
                if best is None or len(prefix) > best[1]:
                    best = (index, len(prefix))
    if best is None:
        raise AssertionError(f"{module} is in no layer of docs/guides/layout.md")
    return best[0]


def imported_modules(module):
    """The vfdrake modules ``module`` imports anywhere in its source (functions included)."""
    tree = ast.parse(MODULES[module].read_text())
    package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1]
                                + ([base] if base else []))
            for alias in node.names:
                candidate = f"{base}.{alias.name}"
                found.add(candidate if candidate in MODULES else base)
    return {name for name in found if name.split(".")[0] == "vfdrake" and name in MODULES}


GRAPH = {module: imported_modules(module) for module in MODULES}


def test_the_readme_states_the_layers():
    assert len(LAYERS) >= 8, LAYERS
    for module in MODULES:
        layer_of(module)  # every module is in a layer


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_flow_down_the_layers(module):
    wrong = [f"{module} (layer {layer_of(module)}) imports {target} "
             f"(layer {layer_of(target)})"
             for target in sorted(GRAPH[module]) if layer_of(target) > layer_of(module)]
    assert not wrong, "\n".join(wrong)


def test_no_import_cycles():
    state, cycles = {}, []

    def visit(module, stack):
        state[module] = "visiting"
        for target in sorted(GRAPH[module]):
            if state.get(target) == "visiting":
                cycles.append(" -> ".join(stack[stack.index(target):] + [target]))
            elif target not in state:
                visit(target, stack + [target])
        state[module] = "done"

    for module in sorted(MODULES):
        if module not in state:
            visit(module, [module])
    assert not cycles, "\n".join(cycles)


def test_the_checker_sees_a_wrong_way_import_inside_a_function(tmp_path, monkeypatch):
    """The checks above would catch core importing experiments lazily, in a function."""
    path = tmp_path / "probe.py"
    path.write_text("def f():\n    from vfdrake.experiments import runner\n")
    monkeypatch.setitem(MODULES, "vfdrake.core.probe", path)
    assert imported_modules("vfdrake.core.probe") == {"vfdrake.experiments.runner"}
    assert layer_of("vfdrake.experiments.runner") > layer_of("vfdrake.core.probe")
