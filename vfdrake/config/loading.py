"""Configs from YAML: every key and value checked against the dataclasses, then ``validate``.

Drake's ``yaml_load_typed`` reads the file into the config dataclasses; before it, every key of
the file is checked against the schema (an unknown or ill-typed key is a ValueError naming its
dotted path: ``hand.stiffness: expected a number, got 'x'``); after it, ``validate`` checks every
value (``yaml_load_typed`` assigns fields after construction, so ``__post_init__`` saw the
defaults only). Every error is one line that starts with the file's name.
"""

import dataclasses
import pathlib
import typing

import yaml
from pydrake.common.yaml import yaml_load, yaml_load_typed

from vfdrake.config.checked import validate


def load_config(schema: type, text: str, name: str = "<string>"):
    """The ``schema`` dataclass in YAML ``text``; ValueError ``'<name>: <path>: ...'`` naming the
    first unknown, ill-typed or out-of-range key, or saying the text is not a mapping."""
    try:
        data = yaml_load(data=text) if text.strip() else None
    except yaml.YAMLError as error:  # its message spans lines: keep the CLI's one line
        raise ValueError(f"{name}: not valid YAML: {' '.join(str(error).split())}") from None
    if not isinstance(data, dict):
        got = "an empty file" if data is None else f"a {type(data).__name__}"
        raise ValueError(f"{name}: expected a mapping of {schema.__name__} fields "
                         f"({', '.join(f.name for f in dataclasses.fields(schema))}), got {got}")
    try:
        _check_keys(data, schema, "")
        config = yaml_load_typed(schema=schema, data=text)
        return validate(config, "")
    except (RuntimeError, TypeError, ValueError) as error:
        raise ValueError(f"{name}: {error}") from None


def load_config_file(schema: type, path) -> object:
    """The ``schema`` dataclass in the YAML file ``path`` (see ``load_config``); ValueError
    naming the file when it is missing, a directory, unreadable or not UTF-8 text."""
    path = pathlib.Path(path)
    if path.is_dir():
        raise ValueError(f"{path}: is a directory; expected a YAML file")
    if not path.exists():
        raise ValueError(f"{path}: does not exist; expected a YAML file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a UTF-8 text file; expected a YAML file") from None
    except OSError as error:
        raise ValueError(f"{path}: cannot be read ({error.strerror})") from None
    return load_config(schema, text, name=str(path))


def _describe(expected):
    if typing.get_origin(expected) is typing.Union:
        return " or ".join(_describe(option) for option in typing.get_args(expected))
    if typing.get_origin(expected) is list:
        return f"a list of ({_describe(typing.get_args(expected)[0])})"
    return {float: "a number", int: "an integer", str: "a string"}.get(
        expected, getattr(expected, "__name__", str(expected)))


def _check_keys(data, schema, prefix):
    """Raises ValueError naming the first key of ``data`` that ``schema`` lacks or mistypes."""
    if data is None:
        return
    if not isinstance(data, dict):
        raise ValueError(f"{prefix.rstrip('.') or 'file'}: expected a mapping, got {data!r}")
    types = typing.get_type_hints(schema)
    for key, value in data.items():
        path = f"{prefix}{key}"
        if key not in types:
            raise ValueError(f"{path}: unknown key (expected one of {sorted(types)})")
        _check_value(value, types[key], path)


def _check_value(value, expected, path):
    origin = typing.get_origin(expected)
    if origin is typing.Union:
        for option in typing.get_args(expected):
            try:
                return _check_value(value, option, path)
            except ValueError:
                pass
        raise ValueError(f"{path}: expected {_describe(expected)}, got {value!r}")
    if dataclasses.is_dataclass(expected):
        _check_keys(value, expected, path + ".")
    elif expected is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{path}: expected a number, got {value!r}")
    elif expected is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{path}: expected an integer, got {value!r}")
    elif expected is str:
        if not isinstance(value, str):
            raise ValueError(f"{path}: expected a string, got {value!r}")
    elif origin is list:
        if not isinstance(value, list):
            raise ValueError(f"{path}: expected a list, got {value!r}")
        (item_type,) = typing.get_args(expected)
        for i, item in enumerate(value):
            _check_value(item, item_type, f"{path}[{i}]")
