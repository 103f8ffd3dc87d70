"""Command-line flags made from the options dataclasses, and options files (TOML or YAML).

Every field of :class:`~pedexo.gait.GaitOptions` and :class:`~pedexo.simulation.SimOptions` is
a flag (``torque_limit`` → ``--torque-limit``), with the help text of the dataclass docstring,
so that nothing is reachable from Python only. ``--options FILE`` reads the same fields from a
TOML or YAML file (optionally under a ``[gait]`` / ``[simulation]`` table); flags given on the
command line win over the file.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from .errors import InvalidInputError, NumberText, PedexoError
from .gait.options import DEFAULT_MODE, MODES, GaitOptions

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "MODE_HELP",
    "add_dataclass_flags",
    "add_mode_argument",
    "field_help",
    "mode_options",
    "number",
    "optional_number",
    "options_from",
    "read_options_file",
]

MODE_HELP = (
    "device (default): rocker feet and GaitOptions.device(): the torque term weighted by the "
    "normative moments and scaled to the child's mass, each torque within 1.45x the child's "
    "normative peak, F_N <= 1.2 m g, no-lift-off margin 2 m/s2; point: point feet, point mode's "
    "GaitOptions() (contact-valid); paper: point feet, GaitOptions.paper() (the paper's "
    "constraints only). Flags given override the mode's options"
)


def mode_options() -> dict[str, GaitOptions]:
    """Each mode's options (:data:`~pedexo.gait.MODES` order, device first), for the flags'
    help (:func:`add_dataclass_flags`)."""
    return {mode: GaitOptions.for_mode(mode) for mode in MODES}


def add_mode_argument(p: argparse.ArgumentParser, help: str = MODE_HELP) -> None:
    """``--mode {device,point,paper}`` (:data:`pedexo.gait.MODES`; default
    :data:`~pedexo.gait.DEFAULT_MODE`)."""
    p.add_argument("--mode", choices=MODES, default=DEFAULT_MODE, help=help)


def field_help(cls: type) -> dict[str, str]:
    """``{field: help}`` from the "Attributes:" section of a dataclass docstring (a line
    ``name: text`` or ``name, other: text`` starts an entry; indented lines continue it)."""
    doc = (cls.__doc__ or "").split("Attributes:", 1)
    if len(doc) < 2:
        return {}
    names = {f.name for f in dataclasses.fields(cls)}
    out: dict[str, str] = {}
    current: list[str] = []
    for line in doc[1].splitlines():
        match = re.match(r"\s{4,8}([a-z_, ]+):\s*(.*)", line)
        keys = [k.strip() for k in match.group(1).split(",")] if match else []
        if match and keys and all(k in names for k in keys):
            current = keys
            for key in keys:
                out[key] = match.group(2)
        elif current and line.strip():
            for key in current:
                out[key] += " " + line.strip()
    return {k: " ".join(v.split()).replace("%", "%%") for k, v in out.items()}


def number(text: str) -> float:
    """A flag's number; one that is not finite (``nan``, ``1e999``) keeps its text
    (:class:`~pedexo.errors.NumberText`), for the range check to echo it."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number: {text!r}") from None
    return value if math.isfinite(value) else NumberText(text)


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid integer: {text!r}") from None


def optional_number(text: str) -> float | None:
    """A flag's number (:func:`number`), or ``None`` for ``none`` or ``off``."""
    return None if text.lower() in ("none", "off") else number(text)


def add_dataclass_flags(
    parser: argparse.ArgumentParser,
    cls: type,
    title: str,
    *,
    skip: tuple[str, ...] = (),
    modes: Mapping[str, Any] | None = None,
    shown: Mapping[str, Any] | None = None,
) -> None:
    """One flag per field of ``cls`` (except ``skip``); absent flags stay out of the
    namespace (``argparse.SUPPRESS``), so that the dataclass default applies. ``modes``
    (``{"device": GaitOptions.device(), ...}``, the first the command's default): each help
    names the modes' values where they differ from the dataclass's (point mode's); ``shown``:
    defaults the command sets itself (the library's ``max_iter``)."""
    group = parser.add_argument_group(title)
    helps = field_help(cls)
    hints = typing.get_type_hints(cls)
    for field in dataclasses.fields(cls):
        if field.name in skip:
            continue
        flag = "--" + field.name.replace("_", "-")
        hint = str(hints[field.name])
        default = field.default
        text = f"{helps.get(field.name, '')} ({_shown_default(field.name, default, modes, shown)})"
        common: dict[str, Any] = {"dest": field.name, "default": argparse.SUPPRESS, "help": text}
        if isinstance(default, bool) and "float" not in hint:
            group.add_argument(flag, action=argparse.BooleanOptionalAction, **common)
        elif isinstance(default, tuple) or "tuple" in hint:
            size = len(default) if isinstance(default, tuple) else 2
            group.add_argument(flag, type=number, nargs=size, metavar="X", **common)
        elif isinstance(default, int) and not isinstance(default, bool):
            group.add_argument(flag, type=_integer, metavar="N", **common)
        elif "float" in hint and ("None" in hint or "bool" in hint):
            group.add_argument(flag, type=optional_number, metavar="X|none", **common)
        elif "int" in hint and "None" in hint:
            group.add_argument(flag, type=_integer, metavar="N", **common)
        elif "float" in hint:
            group.add_argument(flag, type=number, metavar="X", **common)
        else:
            group.add_argument(flag, metavar="TEXT", **common)


def _shown_default(
    name: str, default: Any, modes: Mapping[str, Any] | None, shown: Mapping[str, Any] | None
) -> str:
    """The default a flag's help names: ``shown``'s, or the modes' values (``--mode``) where
    they differ from the dataclass's, or the dataclass's."""
    if shown is not None and name in shown:
        return f"default {shown[name]!r}"
    values = {mode: getattr(options, name) for mode, options in (modes or {}).items()}
    if all(value == default for value in values.values()):
        return f"default {default!r}"
    parts = [f"{mode} mode {_brief(value)}" for mode, value in values.items()]
    if "point" not in values:
        parts.insert(1, f"point mode {_brief(default)}")
    return "default: " + "; ".join(parts)


def _brief(value: Any) -> str:
    """A default as the help shows it: floats to 4 significant digits."""
    if isinstance(value, tuple):
        return "(" + ", ".join(_brief(v) for v in value) + ")"
    if isinstance(value, float):
        return f"{value:.4g}"
    return repr(value)


def read_options_file(path: str, section: str) -> dict[str, Any]:
    """The options in a TOML (``.toml``) or YAML (``.yaml``/``.yml``) file; a table named
    ``section`` is used when present, else the top level."""
    source = Path(path)
    try:
        text = source.read_text(encoding="utf-8")
    except OSError as error:
        raise PedexoError(f"cannot read {path}: {error.strerror or error}") from None
    except UnicodeDecodeError:
        raise InvalidInputError("options file", path, "UTF-8 text") from None
    suffix = source.suffix.lower()
    try:
        if suffix == ".toml":
            data = tomllib.loads(text)
        elif suffix in (".yaml", ".yml"):
            data = yaml.safe_load(text)
        else:
            raise InvalidInputError("options file", path, "a .toml, .yaml or .yml file")
    except (tomllib.TOMLDecodeError, yaml.YAMLError) as error:
        first = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise InvalidInputError(
            "options file", path, f"valid {suffix[1:].upper()} ({first})"
        ) from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise InvalidInputError("options file", path, "a table of option names and values")
    if isinstance(data.get(section), dict):
        data = data[section]
    return dict(data)


def options_from(
    args: argparse.Namespace, cls: type, file_values: dict[str, Any]
) -> dict[str, Any]:
    """The overrides of ``cls``'s defaults: the file's, then the command line's."""
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(file_values) - names)
    if unknown:
        raise InvalidInputError("option", unknown[0], f"a field of {cls.__name__}")
    out = {k: tuple(v) if isinstance(v, list) else v for k, v in file_values.items()}
    out.update({k: v for k, v in vars(args).items() if k in names})
    return {k: tuple(v) if isinstance(v, list) else v for k, v in out.items()}
