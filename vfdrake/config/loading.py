"""Configs from YAML: the file's shape, then every key and value checked against the dataclasses,
then ``validate``.

A file is refused before Drake reads it when it is larger than ``MAX_FILE_BYTES`` (1 MiB),
nests deeper than ``MAX_DEPTH`` (32) levels, expands (through aliases) to more than
``MAX_NODES`` values, or repeats a key in one mapping (``controller.k_d: duplicate key at lines
3 and 5``; YAML itself would keep the last one). Then every key of the file is checked against
the schema (an unknown or ill-typed key is a ValueError naming its dotted path:
``hand.stiffness: expected a number, got 'x'``; a pose's ``translation``, ``!Rpy {deg}`` and
keys too: ``X_WT.translation: expected a list of 3 numbers, got [0.6, 0.0]``); then Drake's
``yaml_load_typed`` reads the file into the config dataclasses (their assignment checks
deferred, ``vfdrake.config.checked.deferred_validation``), and ``validate`` checks every value
once, naming each field by its dotted path from the file's root. Every error is one line of
at most ``MAX_MESSAGE`` characters that starts with the file's name; the values it quotes are
shortened (``vfdrake.core.checks.quote``).
"""

import dataclasses
import pathlib
import typing

import yaml
from pydrake.common.schema import Transform
from pydrake.common.yaml import yaml_load_typed

from vfdrake.config.checked import deferred_validation, field_path, validate
from vfdrake.config.transform import ROTATION_FORMS
from vfdrake.core.checks import MAX_QUOTED, is_real, quote

MAX_FILE_BYTES = 1 << 20
"""The largest config file (or text) read: 1 MiB, some 300 times the largest scenario."""
MAX_DEPTH = 32
"""The deepest nesting of mappings and lists accepted (a scenario needs 6)."""
MAX_NODES = 100_000
"""The most values (mappings, lists and scalars) a file may hold, an alias counted at each use
(so that a few nested aliases cannot expand to millions)."""
MAX_MESSAGE = 400
"""The longest error message, in characters (longer ones are cut, ending in "...")."""

_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Loader(_LOADER):
    """Reads YAML as Drake's ``yaml_load`` does (a tag such as ``!Rpy`` on a mapping becomes
    its ``_tag`` item), in C when PyYAML has libyaml."""


def _tagged_mapping(loader, tag, node):
    result = loader.construct_mapping(node)
    result["_tag"] = tag
    return result


_Loader.add_multi_constructor("", _tagged_mapping)


def load_config(schema: type, text: str, name: str = "<string>"):
    """The ``schema`` dataclass in YAML ``text``; ValueError ``'<name>: <path>: ...'`` (one
    line) naming the first unknown, repeated, ill-typed or out-of-range key, or saying the
    text is too large, too deep or not a mapping."""
    try:
        return _load(schema, text)
    except (RuntimeError, TypeError, ValueError, RecursionError) as error:
        raise ValueError(_one_line(f"{name}: {error}")) from None


def load_config_file(schema: type, path) -> object:
    """The ``schema`` dataclass in the YAML file ``path`` (see ``load_config``); ValueError
    naming the file when it is missing, a directory, unreadable, larger than
    ``MAX_FILE_BYTES`` or not UTF-8 text."""
    path = pathlib.Path(path)
    if path.is_dir():
        raise ValueError(f"{path}: is a directory; expected a YAML file")
    if not path.exists():
        raise ValueError(f"{path}: does not exist; expected a YAML file")
    try:
        with path.open("rb") as file:
            data = file.read(MAX_FILE_BYTES + 1)
    except OSError as error:
        raise ValueError(f"{path}: cannot be read ({error.strerror})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ValueError(f"{path}: {_too_large()}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a UTF-8 text file; expected a YAML file") from None
    return load_config(schema, text, name=str(path))


def _too_large():
    return (f"larger than {MAX_FILE_BYTES} bytes (1 MiB), the most a config file may have; "
            "expected a YAML file")


def _short(key):
    """A key as a path names it: a string as it is (cut to MAX_QUOTED characters), else
    quoted."""
    if not isinstance(key, str):
        return quote(key)
    return key if len(key) <= MAX_QUOTED else key[:MAX_QUOTED - 3] + "..."


def _one_line(message):
    message = " ".join(message.split())
    return message if len(message) <= MAX_MESSAGE else message[:MAX_MESSAGE - 3] + "..."


def _load(schema, text):
    if len(text) > MAX_FILE_BYTES or len(text.encode("utf-8")) > MAX_FILE_BYTES:
        raise ValueError(_too_large())
    data = _read_yaml(text)
    if not isinstance(data, dict):
        got = "an empty file" if data is None else f"a {type(data).__name__}"
        raise ValueError(f"expected a mapping of {schema.__name__} fields "
                         f"({', '.join(f.name for f in dataclasses.fields(schema))}), got {got}")
    _check_keys(data, schema, "")
    with deferred_validation():  # validate names each field by its path from the root
        config = yaml_load_typed(schema=schema, data=text)
    return validate(config, "")


def _read_yaml(text):
    """The YAML ``text`` as Python data, as Drake's ``yaml_load`` gives it (root keys that
    start with "_", Drake's private templates, removed), after ``_check_structure``."""
    if not text.strip():
        return None
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_structure(node)
        data = loader.construct_document(node)
    except yaml.YAMLError as error:  # its message spans lines: keep the CLI's one line
        if "maximum nesting depth" in str(error):  # libyaml's own limit (1000 levels)
            mark = getattr(error, "problem_mark", None)
            raise ValueError(_too_deep(mark.line + 1 if mark else "?")) from None
        raise ValueError(f"not valid YAML: {' '.join(str(error).split())}") from None
    finally:
        loader.dispose()
    if isinstance(data, dict):
        data = {key: value for key, value in data.items()
                if not (isinstance(key, str) and key.startswith("_"))}
    return data


def _too_deep(line):
    return (f"nested deeper than {MAX_DEPTH} levels at line {line}; expected a config's "
            "mappings and lists")


def _check_structure(root):
    """Raises ValueError for a node tree nested deeper than MAX_DEPTH, expanding to more than
    MAX_NODES values, with a recursive alias, a repeated key in a mapping or a tag on
    anything but a mapping; paths as ``controller.safety.planes[0]``."""
    sizes, heights, on_path = {}, {}, set()
    stack = [(root, 1, "", False)]
    while stack:
        node, depth, path, done = stack.pop()
        key = id(node)
        children = _children(node, path)
        if done:
            on_path.discard(key)
            sizes[key] = 1 + sum(sizes[id(child)] for child, _ in children)
            heights[key] = 1 + max((heights[id(child)] for child, _ in children), default=0)
            if sizes[key] > MAX_NODES:
                raise ValueError(f"{path or 'file'}: more than {MAX_NODES} values (an alias "
                                 "counts at each use); expected a config's mappings and lists")
            continue
        line = node.start_mark.line + 1
        if key in sizes:  # an alias of a node checked already: its parent counts it again
            if depth - 1 + heights[key] > MAX_DEPTH:
                raise ValueError(_too_deep(line))
            continue
        if key in on_path:
            raise ValueError(f"{path or 'file'}: a recursive alias at line {line}; expected "
                             "a config's mappings and lists")
        if depth > MAX_DEPTH:
            raise ValueError(_too_deep(line))
        if node.tag.startswith("!") and not isinstance(node, yaml.MappingNode):
            raise ValueError(f"{path or 'file'}: a tag ({quote(node.tag)}) on a "
                             f"{'list' if isinstance(node, yaml.SequenceNode) else 'scalar'} "
                             f"at line {line}; expected tags on mappings only (!Rpy {{deg: "
                             "[...]})")
        if isinstance(node, yaml.MappingNode):
            _check_unique_keys(node, path)
        on_path.add(key)
        stack.append((node, depth, path, True))
        stack.extend((child, depth + 1, child_path, False) for child, child_path in children)


def _children(node, path):
    """(child node, its dotted path) of a mapping (its keys and values) or a list."""
    if isinstance(node, yaml.MappingNode):
        pairs = []
        for key, value in node.value:
            inner = field_path(path, _short(key.value) if isinstance(key, yaml.ScalarNode)
                               else "?")
            pairs += [(key, inner), (value, inner)]
        return pairs
    if isinstance(node, yaml.SequenceNode):
        return [(item, f"{path}[{i}]") for i, item in enumerate(node.value)]
    return []


def _check_unique_keys(node, path):
    first_lines = {}
    for key, _ in node.value:
        if not isinstance(key, yaml.ScalarNode) or key.value == "<<":
            continue
        line = key.start_mark.line + 1
        if key.value in first_lines:
            raise ValueError(f"{field_path(path, _short(key.value))}: duplicate key at lines "
                             f"{first_lines[key.value]} and {line}; expected each key once")
        first_lines[key.value] = line


def _describe(expected):
    if typing.get_origin(expected) is typing.Union:
        return " or ".join(_describe(option) for option in typing.get_args(expected))
    if typing.get_origin(expected) is list:
        item = typing.get_args(expected)[0]
        plural = {float: "numbers", int: "integers", str: "strings"}.get(item)
        return f"a list of {plural}" if plural else f"a list of ({_describe(item)})"
    return {float: "a number", int: "an integer", str: "a string", type(None): "null"}.get(
        expected, getattr(expected, "__name__", str(expected)))


def _check_keys(data, schema, prefix):
    """Raises ValueError naming the first key of ``data`` that ``schema`` lacks or mistypes."""
    if data is None:
        return
    path = prefix.rstrip(".") or "file"
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping, got {quote(data)}")
    if "_tag" in data:
        raise ValueError(f"{path}: a tag ({quote(data['_tag'])}) on a {schema.__name__}; "
                         "expected an untagged mapping")
    types = typing.get_type_hints(schema)
    for key, value in data.items():
        if key not in types:
            raise ValueError(f"{prefix}{_short(key)}: unknown key (expected one of "
                             f"{sorted(types)})")
        _check_value(value, types[key], f"{prefix}{key}")


def _check_value(value, expected, path):
    origin = typing.get_origin(expected)
    if origin is typing.Union:
        for option in typing.get_args(expected):
            try:
                return _check_value(value, option, path)
            except ValueError:
                pass
        raise ValueError(f"{path}: expected {_describe(expected)}, got {quote(value)}"
                         f"{_hint(value)}")
    if dataclasses.is_dataclass(expected):
        _check_keys(value, expected, path + ".")
    elif expected is Transform:
        _check_transform(value, path)
    elif expected is float:
        if not is_real(value):
            raise ValueError(f"{path}: expected a number, got {quote(value)}{_hint(value)}")
    elif expected is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{path}: expected an integer, got {quote(value)}")
    elif expected is str:
        if not isinstance(value, str):
            raise ValueError(f"{path}: expected a string, got {quote(value)}")
    elif expected is type(None):
        if value is not None:
            raise ValueError(f"{path}: expected null, got {quote(value)}")
    elif origin is list:
        if not isinstance(value, list):
            raise ValueError(f"{path}: expected a list, got {quote(value)}")
        (item_type,) = typing.get_args(expected)
        for i, item in enumerate(value):
            _check_value(item, item_type, f"{path}[{i}]")
    elif origin is dict:
        if not isinstance(value, dict) or "_tag" in value:
            raise ValueError(f"{path}: expected a mapping, got {quote(value)}")
        key_type, item_type = typing.get_args(expected)
        for key, item in value.items():
            _check_value(key, key_type, f"{path} key {quote(key)}")
            _check_value(item, item_type, f"{path}[{quote(key)}]")


# A Transform (pydrake.common.schema) as YAML: its keys, its rotations' tags and their keys.
_TRANSFORM_KEYS = ("base_frame", "translation", "rotation")
_ROTATION_KEYS = {"!Rpy": ("deg",), "!AngleAxis": ("angle_deg", "axis"), "!Identity": ()}


def _check_transform(value, path):
    """A pose as Drake's schema.Transform reads it, deterministic: its keys, a translation of
    3 numbers, a rotation !Rpy, !AngleAxis or !Identity with its keys and numbers."""
    if not isinstance(value, dict) or "_tag" in value:
        raise ValueError(f"{path}: expected a mapping {{translation: [x, y, z], rotation: "
                         f"{ROTATION_FORMS}}}, got {quote(value)}")
    _check_known(value, _TRANSFORM_KEYS, path)
    if "base_frame" in value:
        _check_value(value["base_frame"], typing.Optional[str], f"{path}.base_frame")
    if "translation" in value:
        _check_numbers(value["translation"], 3, f"{path}.translation")
    if "rotation" not in value:
        return
    rotation, inner = value["rotation"], f"{path}.rotation"
    if rotation == {}:  # the identity, as Drake's yaml_dump_typed writes it (untagged)
        return
    tag = rotation.get("_tag") if isinstance(rotation, dict) else None
    if tag not in _ROTATION_KEYS:
        raise ValueError(f"{inner}: expected {ROTATION_FORMS}, got {quote(rotation)}")
    _check_known(rotation, _ROTATION_KEYS[tag] + ("_tag",), inner)
    if "deg" in rotation:
        _check_numbers(rotation["deg"], 3, f"{inner}.deg")
    if "axis" in rotation:
        _check_numbers(rotation["axis"], 3, f"{inner}.axis")
    if "angle_deg" in rotation and not is_real(rotation["angle_deg"]):
        raise ValueError(f"{inner}.angle_deg: expected a number, got "
                         f"{quote(rotation['angle_deg'])}")


def _hint(value):
    """Why a string that reads as a number is one: YAML 1.1 (PyYAML, Drake's Python loader)
    reads ``1e-9`` as a string, ``1.0e-9`` as a number."""
    if isinstance(value, str) and len(value) < 40:
        try:
            float(value)
        except ValueError:
            return ""
        return (" (a string in YAML: write the number without quotes, and an exponent with a "
                "dot, as 1.0e-9)")
    return ""


def _check_known(mapping, keys, path):
    for key in mapping:
        if key not in keys:
            expected = sorted(k for k in keys if k != "_tag")
            raise ValueError(f"{path}.{_short(key)}: unknown key (expected one of {expected})")


def _check_numbers(value, size, path):
    """``size`` numbers (a pose is deterministic: Drake's distributions are refused)."""
    if not (isinstance(value, list) and len(value) == size and all(map(is_real, value))):
        raise ValueError(f"{path}: expected a list of {size} numbers, got {quote(value)}")
