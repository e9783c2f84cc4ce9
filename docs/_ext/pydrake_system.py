"""``.. pydrake_system::``: a LeafSystem's ports drawn as pydrake's reference draws them.

The directive's body is the YAML block pydrake's docstrings use::

    .. pydrake_system::

        name: VFProjector
        input_ports:
        - X_WT
        output_ports:
        - e

HTML output is a three-column table (inputs left, the system's box, outputs right) styled by
``_static/pydrake_system.css``; other builders get the YAML as a literal block. No network.
"""

import html

import yaml
from docutils import nodes
from docutils.parsers.rst import Directive
from sphinx import addnodes

KEYS = ("name", "input_ports", "output_ports")


def parse_block(text: str) -> dict:
    """Returns ``{"name", "input_ports", "output_ports"}`` from a block's YAML.

    Args:
        text: the directive's body.

    Raises:
        ValueError: the YAML is not a mapping of those keys, with a name and string ports.
    """
    data = yaml.safe_load(text)
    if not isinstance(data, dict) or not isinstance(data.get("name"), str):
        raise ValueError("pydrake_system: expected a mapping with a 'name' string")
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise ValueError(f"pydrake_system: unknown keys {unknown}; expected {list(KEYS)}")
    for key in KEYS[1:]:
        ports = data.setdefault(key, [])
        if not isinstance(ports, list) or not all(isinstance(p, str) for p in ports):
            raise ValueError(f"pydrake_system: {key}: expected a list of port names")
    return data


def render_html(data: dict) -> str:
    """Returns the HTML table of one system: input ports, the box, output ports.

    Args:
        data: a parsed block (``parse_block``).
    """
    def ports(names, side):
        rows = "".join(f'<div class="pydrake-port">{html.escape(name)}</div>' for name in names)
        return f'<td class="pydrake-ports pydrake-{side}">{rows}</td>'

    return ('<table class="pydrake-system"><tbody><tr>'
            f'{ports(data["input_ports"], "inputs")}'
            f'<td class="pydrake-box">{html.escape(data["name"])}</td>'
            f'{ports(data["output_ports"], "outputs")}'
            '</tr></tbody></table>')


class PydrakeSystem(Directive):
    """The ``pydrake_system`` directive (body: the YAML block)."""

    has_content = True

    def run(self):
        text = "\n".join(self.content)
        try:
            data = parse_block(text)
        except (ValueError, yaml.YAMLError) as error:
            raise self.error(str(error).splitlines()[0]) from error
        container = nodes.container(classes=["pydrake-system-block"])
        container += nodes.raw("", render_html(data), format="html")
        container += addnodes.only("", nodes.literal_block(text, text), expr="not html")
        return [container]


def setup(app):
    """Registers the directive and its stylesheet."""
    app.add_directive("pydrake_system", PydrakeSystem)
    app.add_css_file("pydrake_system.css")
    return {"parallel_read_safe": True, "parallel_write_safe": True}
