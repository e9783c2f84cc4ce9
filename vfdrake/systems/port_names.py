"""Deprecated port names: the names a block's ports had before they took Drake's, kept for one
release.

Drake cannot export one diagram input under two names (an input port is fed by one source), so
a renamed port is one port under its new name, and the old name still resolves, with a
DeprecationWarning, through ``GetInputPort``/``GetOutputPort``/``HasInputPort``/
``HasOutputPort`` of the block (a Python-side alias: C++ code and ``get_input_port(i)`` see
the new name only). Each block lists its renames in ``RENAMED_INPUTS``/``RENAMED_OUTPUTS``
(old name -> new name); CHANGELOG.md lists them all.
"""

import warnings


def _current(system, name, renamed, kind):
    new = renamed.get(name)
    if new is None:
        return name
    warnings.warn(f"{type(system).__name__}: the {kind} port {name!r} is now {new!r} (Drake's "
                  f"name); {name!r} is deprecated and will be removed in the next release",
                  DeprecationWarning, stacklevel=3)
    return new


class RenamedPorts:
    """Mixin (before the Drake system class in the bases): old port names resolve to the new
    ones, with a DeprecationWarning."""

    RENAMED_INPUTS: dict[str, str] = {}
    RENAMED_OUTPUTS: dict[str, str] = {}

    def GetInputPort(self, port_name: str):
        return super().GetInputPort(_current(self, port_name, self.RENAMED_INPUTS, "input"))

    def GetOutputPort(self, port_name: str):
        return super().GetOutputPort(_current(self, port_name, self.RENAMED_OUTPUTS, "output"))

    def HasInputPort(self, port_name: str) -> bool:
        return super().HasInputPort(self.RENAMED_INPUTS.get(port_name, port_name))

    def HasOutputPort(self, port_name: str) -> bool:
        return super().HasOutputPort(self.RENAMED_OUTPUTS.get(port_name, port_name))
