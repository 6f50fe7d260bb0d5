"""Dataclass configs filled from YAML files and ``--set key=value`` overrides.

Each stage (grid, model, train, matcher, simulator, ...) defines a dataclass
of plain typed fields in its own module; a root dataclass nests them. YAML in
``configs/`` mirrors the nesting. This module is generic: it turns a mapping
into such a dataclass tree, rejecting unknown keys and values of the wrong
type, applies dotted overrides (``train.lr=3e-4``) with the same checks, and
turns the result back into a plain dict to write next to every run.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

from gridodom.errors import ConfigError
from gridodom.io import atomic_write_text

__all__ = [
    "find_config", "PACKAGED_CONFIGS", "from_dict", "to_dict", "load_config", "parse_override", "apply_overrides", "save_config"]

T = TypeVar("T")


def _is_dataclass_type(tp) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _coerce(value: Any, tp, where: str):
    """Check/convert ``value`` to the annotated type ``tp``; ConfigError naming ``where``."""
    origin = typing.get_origin(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        for a in args:
            if a is type(None):
                continue
            try:
                return _coerce(value, a, where)
            except ConfigError:
                pass
        raise ConfigError(f"{where}: {value!r} matches none of {tp}")
    if origin is typing.Literal:
        if value not in typing.get_args(tp):
            raise ConfigError(f"{where}: {value!r} is not one of {list(typing.get_args(tp))}")
        return value
    if origin in (list, tuple):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        args = typing.get_args(tp)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(args) != len(value):
                raise ConfigError(f"{where}: expected {len(args)} values, got {len(value)}")
            return tuple(_coerce(v, a, f"{where}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
        inner = args[0] if args else Any
        out = [_coerce(v, inner, f"{where}[{i}]") for i, v in enumerate(value)]
        return tuple(out) if origin is tuple else out
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: expected a mapping, got {value!r}")
        return dict(value)
    if _is_dataclass_type(tp):
        return from_dict(tp, value, where)
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{where}: expected true/false, got {value!r}")
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, str):
            # YAML 1.1 reads "1e-4" (no dot) as a string; accept numeric text for float fields
            try:
                return float(value)
            except ValueError:
                pass
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        return value
    if isinstance(tp, type) and not isinstance(value, tp):
        raise ConfigError(f"{where}: expected {tp.__name__}, got {value!r}")
    return value


def from_dict(cls: type[T], data: dict | None, where: str = "config") -> T:
    """Build dataclass ``cls`` from a mapping; unknown keys and bad types raise ConfigError."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown}; known: {sorted(fields)}")
    kwargs = {k: _coerce(v, hints[k], f"{where}.{k}") for k, v in data.items()}
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{where}: {e}") from e


def to_dict(cfg) -> dict:
    """A dataclass tree as plain dicts/lists (tuples become lists), for YAML/JSON."""

    def conv(v):
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            return {f.name: conv(getattr(v, f.name)) for f in dataclasses.fields(v)}
        if isinstance(v, (list, tuple)):
            return [conv(x) for x in v]
        if isinstance(v, dict):
            return {k: conv(x) for k, x in v.items()}
        return v

    return conv(cfg)


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"train.lr=3e-4"`` -> (["train", "lr"], 3e-4); the value is parsed as YAML."""
    if "=" not in text:
        raise ConfigError(f"--set {text!r}: expected key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key or any(not p for p in key.split(".")):
        raise ConfigError(f"--set {text!r}: empty key")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError as e:
        raise ConfigError(f"--set {text!r}: value is not valid YAML ({e})") from e
    return key.split("."), value


def apply_overrides(data: dict, overrides: list[str] | None, cls=None) -> dict:
    """Apply dotted ``key=value`` overrides to a nested mapping (in a copy).

    When ``cls`` (the root dataclass) is given, each key path is checked
    against its fields so that a typo is rejected with the list of known keys.
    """
    import copy

    out = copy.deepcopy(data)
    for text in overrides or []:
        path, value = parse_override(text)
        node = out
        tp = cls
        for depth, part in enumerate(path):
            if tp is not None:
                names = {f.name: f for f in dataclasses.fields(tp)}
                if part not in names:
                    where = ".".join(path[:depth]) or "config"
                    raise ConfigError(f"--set {text!r}: {where} has no key {part!r}; known: {sorted(names)}")
                hint = typing.get_type_hints(tp)[part]
                tp = hint if _is_dataclass_type(hint) else None
                if depth < len(path) - 1 and tp is None:
                    raise ConfigError(f"--set {text!r}: {'.'.join(path[:depth + 1])} is not a section")
            if depth == len(path) - 1:
                node[part] = value
            else:
                child = node.get(part)
                if child is None:
                    child = node[part] = {}
                if not isinstance(child, dict):
                    raise ConfigError(f"--set {text!r}: {'.'.join(path[:depth + 1])} is not a section")
                node = child
    return out


PACKAGED_CONFIGS = Path(__file__).parent / "configs"  # the repository's configs/, shipped in the package


def find_config(path) -> Path:
    """``path`` if it is a file, else the packaged config of that name (``configs/csm.yaml`` or ``csm.yaml``
    -> ``gridodom/configs/csm.yaml``), so that an installed package runs from any working directory."""
    p = Path(path)
    if p.is_file():
        return p
    rel = Path(*p.parts[1:]) if p.parts and p.parts[0] == "configs" else p
    if not p.is_absolute() and (PACKAGED_CONFIGS / rel).is_file():
        return PACKAGED_CONFIGS / rel
    raise ConfigError(f"config file {path} does not exist (looked in {Path.cwd()} and in the packaged "
                      f"configs {PACKAGED_CONFIGS})")


def load_config(cls: type[T], path=None, overrides: list[str] | None = None) -> T:
    """Root config ``cls`` from an optional YAML file (see ``find_config``) plus overrides, validated."""
    data: dict = {}
    where = "config"
    if path is not None:
        path = find_config(path)
        try:
            data = yaml.safe_load(path.read_text("utf-8")) or {}
        except yaml.YAMLError as e:
            raise ConfigError(f"{path}: not valid YAML ({e})") from e
        where = str(path)
    data = apply_overrides(data, overrides, cls)
    return from_dict(cls, data, where)


def save_config(path, cfg, header: str = "") -> Path:
    """Write the resolved config as YAML, atomically; ``header`` lines go first as comments."""
    head = "".join(f"# {line}\n" for line in header.splitlines())
    return atomic_write_text(path, head + yaml.safe_dump(to_dict(cfg), sort_keys=False))
