"""Typed construction of (frozen) parameter dataclasses from checked, untyped YAML.

Drake's ``yaml_load_typed`` fills a dataclass by assigning its fields one by one, so it
cannot build a frozen one. :func:`load_typed` builds the same value by construction: each
dataclass from its defaults with the file's keys put on top (``dataclasses.replace``,
recursively, so a nested section keeps the defaults of the keys the file leaves out, as
``yaml_load_typed`` does); lists replace, mappings merge. Drake's own types (model
directives, plant configs, transforms) are still read by ``yaml_load_typed``.

Run :func:`~assistive_drake.validation.check_schema` on the node first: this function
assumes the node fits the schema.
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing

import numpy as np

__all__ = ["load_typed", "replace_nested"]

_MISSING = object()


def load_typed(schema, node, default=_MISSING):
    """The value of type ``schema`` that the (checked) YAML ``node`` describes, on top of
    ``default`` (or the type's own defaults)."""
    origin = typing.get_origin(schema)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(schema) if a is not type(None)]
        if node is None:
            return None
        if len(options) == 1:
            return load_typed(options[0], node, _MISSING if default is None else default)
        return _drake_load(schema, node, default)  # a Drake variant (e.g. a Rotation)
    if schema is float:
        return float(node)
    if schema is int:
        return int(node)
    if schema in (bool, str):
        return node
    if schema is np.ndarray:
        return np.array(node if isinstance(node, list) else [node], dtype=float)
    if origin in (list, typing.List):
        (item,) = typing.get_args(schema)
        return [load_typed(item, x) for x in node]
    if origin in (dict, typing.Dict):
        _, item = typing.get_args(schema)
        out = dict(default) if isinstance(default, dict) else {}
        for key, x in node.items():
            out[key] = load_typed(item, x, out.get(key, _MISSING))
        return out
    if dataclasses.is_dataclass(schema):
        base = schema() if default is _MISSING else default
        hints = _hints(schema)
        changes = {key: load_typed(hints[key], x, getattr(base, key))
                   for key, x in node.items() if key != "_tag"}
        return dataclasses.replace(base, **changes) if changes else base
    return _drake_load(schema, node, default)


@functools.cache
def _hints(schema) -> dict:
    return typing.get_type_hints(schema)


@functools.cache
def _wrapper(schema):
    """A one-field dataclass around a Drake type, for ``yaml_load_typed``."""
    return dataclasses.make_dataclass("_Value", [("value", schema, dataclasses.field(
        default=None))])


def _drake_load(schema, node, default):
    from pydrake.common.yaml import yaml_dump, yaml_load_typed
    wrapper = _wrapper(schema)
    if default is _MISSING:
        variant = typing.get_origin(schema) in (typing.Union, types.UnionType)
        default = None if variant else schema()
    defaults = wrapper(value=default)
    return yaml_load_typed(schema=wrapper, data=yaml_dump({"value": node}),
                           defaults=defaults).value


def replace_nested(obj, changes: dict):
    """A copy of the (frozen) dataclass ``obj`` with ``changes`` applied, each key a dotted
    path as in a scenario file: ``replace_nested(params, {"walls.table_z": 0.8})``."""
    direct, deeper = {}, {}
    for path, value in changes.items():
        head, _, rest = path.partition(".")
        if rest:
            deeper.setdefault(head, {})[rest] = value
        else:
            direct[head] = value
    for head, sub in deeper.items():
        if head in direct:
            raise ValueError(f"replace_nested: {head!r} is both replaced and changed inside")
        direct[head] = replace_nested(getattr(obj, head), sub)
    return dataclasses.replace(obj, **direct)
