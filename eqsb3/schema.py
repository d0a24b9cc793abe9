"""Typed YAML -> dataclasses, with one-line errors: the machinery under every config of eqsb3.

The trainer's, a sweep's and a tune config are dataclasses whose type hints are the schema.
:func:`build` checks a mapping parsed from YAML against them: an unknown key gets the closest
known one as a suggestion, a wrong type says what was expected and what was found, each as a
one-line :class:`ConfigError`, ``<dotted key>: expected ..., found ...``. ``--set`` overrides
(:func:`apply_overrides`) go into the raw mapping first, so a typo there reads the same. Not
pydantic or cattrs: their errors are several lines (an adapter is as long as these checks).
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import os
import sys
import types
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal, NoReturn, Union, get_args, get_origin, get_type_hints

import yaml

EXIT_CONFIG_ERROR, EXIT_INTERRUPTED = 2, 130  # of every command-line tool
NEWLINE_END = "\n..."  # what yaml.safe_dump adds after a plain scalar
#: An integer of at least 1 / at least 0, as a type hint of a schema field (:func:`convert` checks it).
PositiveInt, NonNegativeInt = Annotated[int, 1], Annotated[int, 0]


class ConfigError(ValueError):
    """A config problem, reported as one line ``<key>: <what was expected, what was found>``."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(f"{key}: {message}")
        self.key, self.message = key, message


# ----------------------------------------------------------------------------- words
def cli_error(prog: str, exc: ConfigError | KeyboardInterrupt) -> int:
    """A command-line tool's one line on stderr for a config error (exit 2) or Ctrl-C (exit 130)."""
    interrupted = isinstance(exc, KeyboardInterrupt)
    print(f"{prog}: interrupted" if interrupted else f"{prog}: error: {exc}", file=sys.stderr)
    return EXIT_INTERRUPTED if interrupted else EXIT_CONFIG_ERROR


def run_cli(main: Callable[[], int]) -> NoReturn:
    """``sys.exit(main())`` of a command-line tool, without a traceback when its output goes to a
    pipe closed early (``... --dry-run | head``): Python's recipe, stdout pointed at devnull."""
    try:
        code = main()
        sys.stdout.flush()
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 1
    sys.exit(code)


def describe_type(tp: Any) -> str:
    """A reader's name for a type hint ("an integer", "one of 'a', 'b'", ...)."""
    origin = get_origin(tp)
    if tp is Any:
        return "any value"
    if origin is Annotated:
        return "a positive integer" if get_args(tp)[1] == 1 else "an integer >= 0"
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        parts = [describe_type(a) for a in args if a is not type(None)]
        if type(None) in args:
            parts.append("null")
        return ", ".join(parts[:-1]) + " or " + parts[-1] if len(parts) > 1 else parts[0]
    if origin is Literal:
        choices = get_args(tp)
        return repr(choices[0]) if len(choices) == 1 else "one of " + ", ".join(repr(a) for a in choices)
    if origin is list:
        (item,) = get_args(tp)
        plural = {int: "integers", PositiveInt: "positive integers", float: "numbers", str: "strings"}
        return f"a list of {plural.get(item) or '(' + describe_type(item) + ')'}"
    if origin is dict or tp is dict or dataclasses.is_dataclass(tp):
        return "a mapping"
    return {bool: "true/false", int: "an integer", float: "a number", str: "a string"}.get(tp, str(tp))


def describe_value(value: Any) -> str:
    """A short rendering of a found value with its YAML type."""
    if value is None:
        return "null"
    kind = {bool: "boolean", int: "integer", float: "number", str: "string", list: "list", dict: "mapping"}
    text = repr(value)
    return f"{text if len(text) <= 60 else text[:57] + '...'} ({kind.get(type(value), type(value).__name__)})"


def suggest(word: str, choices: Sequence[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest choice, or an empty string."""
    match = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""


def one_line(exc: BaseException) -> str:
    """An exception as one short line."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 200 else text[:197] + "..."


# ----------------------------------------------------------------------------- checking
def convert(value: Any, tp: Any, key: str) -> Any:
    """``value`` checked against the type hint ``tp`` and converted
    (raises :class:`ConfigError` when the value does not fit)."""
    origin = get_origin(tp)
    expected = f"expected {describe_type(tp)}, found {describe_value(value)}"
    if tp is Any:
        return value
    if origin is Annotated:  # PositiveInt, NonNegativeInt: the least value
        if isinstance(value, bool) or not isinstance(value, int) or value < get_args(tp)[1]:
            raise ConfigError(key, expected)
        return value
    if dataclasses.is_dataclass(tp):
        return build(tp, value, key)  # type: ignore[arg-type]
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        arms = [a for a in args if a is not type(None)]
        for arm in arms:
            try:
                return convert(value, arm, key)
            except ConfigError as exc:
                if len(arms) == 1 and exc.key != key:  # Optional[X]: X's own, more precise, error
                    raise
        raise ConfigError(key, expected)
    if origin is Literal:
        choices = get_args(tp)
        if value in choices and type(value) in {type(c) for c in choices}:
            return value
        hint = suggest(value, [str(c) for c in choices]) if isinstance(value, str) else ""
        raise ConfigError(key, f"expected {describe_type(tp)}{hint}, found {describe_value(value)}")
    if origin is list:
        if not isinstance(value, list):
            raise ConfigError(key, expected)
        (item,) = get_args(tp)
        return [convert(v, item, f"{key}[{i}]") for i, v in enumerate(value)]
    if origin is dict or tp is dict:
        if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
            raise ConfigError(key, f"expected a mapping with string keys, found {describe_value(value)}")
        item = get_args(tp)[1] if get_args(tp) else Any
        return {k: convert(v, item, f"{key}.{k}") for k, v in value.items()}
    if tp is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if tp in (bool, str) and isinstance(value, tp):
        return value
    if tp is int and isinstance(value, int) and not isinstance(value, bool):
        return value
    raise ConfigError(key, expected)


def build(cls: type, data: Any, prefix: str = "") -> Any:
    """Build the dataclass ``cls`` from a mapping whose dotted key is ``prefix`` (``""``: the top)
    (raises :class:`ConfigError` on an unknown key or a value of the wrong type)."""
    if not isinstance(data, dict):
        raise ConfigError(prefix or "config", f"expected a mapping, found {describe_value(data)}")
    hints = get_type_hints(cls, include_extras=True)
    names = [f.name for f in dataclasses.fields(cls)]
    kwargs = {}
    for key, value in data.items():
        dotted = f"{prefix}.{key}" if prefix else str(key)
        if key not in names:
            hint = suggest(str(key), names) or getattr(cls, "unknown_key_hint", "").format(key=key)
            raise ConfigError(dotted, f"unknown key{hint}; expected one of {', '.join(names)}")
        kwargs[key] = convert(value, hints[key], dotted)
    return cls(**kwargs)


def check_folder_name(key: str, name: str | None) -> None:
    """:raises ConfigError: unless ``name`` can be a folder: non-empty, no ``/``, not ``.`` or ``..``"""
    if not name or "/" in name or name in {".", ".."}:
        raise ConfigError(key, f"expected a folder name without '/', found {describe_value(name)}")


def check_seeds(key: str, seeds: Sequence[int]) -> None:
    """:raises ConfigError: unless ``seeds`` is a non-empty list of distinct non-negative integers"""
    if not seeds or any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise ConfigError(key, f"expected a non-empty list of distinct integers >= 0, found {list(seeds)}")


# ----------------------------------------------------------------------------- YAML and overrides
def read_yaml(path: Path, key: str = "--config") -> dict[str, Any]:
    """Read a YAML mapping (an empty file is ``{}``)
    (raises :class:`ConfigError` when the file is unreadable, not YAML, or not a mapping)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(key, f"expected a readable file, found {exc.strerror}: {str(path)!r}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "a syntax error"
        raise ConfigError(key, f"expected valid YAML, found {problem}{where} in {str(path)!r}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(key, f"expected a YAML mapping, found {describe_value(data)} in {str(path)!r}")
    return data


class YamlDumper(yaml.SafeDumper):
    """YAML in block style, except lists of scalars, which stay on one line (``[4, 4]``)."""

    def represent_list(self, data: list[Any]) -> yaml.Node:
        flow = all(not isinstance(item, (list, dict)) for item in data)
        return self.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


YamlDumper.add_representer(list, YamlDumper.represent_list)


def dump_yaml(data: dict[str, Any], header: str = "") -> str:
    """Plain data as YAML text (keys in order), with comment lines first."""
    lines = "".join(f"# {line}\n" for line in header.splitlines())
    return lines + yaml.dump(data, Dumper=YamlDumper, sort_keys=False, default_flow_style=False, width=100)


def parse_override(text: str) -> tuple[str, Any]:
    """Parse one ``--set KEY=VALUE`` (dotted key; the value is parsed as YAML)
    (raises :class:`ConfigError` on a missing ``=``, an empty key part, or a value that is not YAML)."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise ConfigError(
            "--set", f"expected KEY=VALUE with a dotted KEY such as algo.name=dqn, found {text!r}"
        )
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError:
        raise ConfigError(key, f"expected a YAML value after '=', found {raw!r}") from None
    return key, value


def format_override(key: str, value: Any) -> str:
    """A ``KEY=VALUE`` override (as the trainer's ``--set``) that parses back to ``value``
    (raises :class:`ConfigError` when it does not survive the round trip, e.g. a multi-line string)."""
    try:
        text = yaml.safe_dump(value, default_flow_style=True, width=10**9, sort_keys=False).strip()
    except yaml.YAMLError:
        raise ConfigError(key, f"expected a YAML value, found {describe_value(value)}") from None
    override = f"{key}={text.removesuffix(NEWLINE_END).strip()}"
    if "\n" in override or parse_override(override) != (key, value):
        raise ConfigError(key, f"expected a value that fits on one line, found {describe_value(value)}")
    return override


def apply_overrides(data: dict[str, Any], overrides: Sequence[str]) -> dict[str, Any]:
    """Apply ``KEY=VALUE`` overrides in order to a copy of raw config data, creating missing
    mappings (the schema then reports an unknown key as if it were in the file)."""
    data = copy.deepcopy(data)
    for text in overrides:
        key, value = parse_override(text)
        parts = key.split(".")
        node = data
        for depth, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            elif not isinstance(child, dict):
                raise ConfigError(
                    ".".join(parts[: depth + 1]),
                    f"expected a mapping to set {parts[depth + 1]!r} in, found {describe_value(child)}",
                )
            node = child
        node[parts[-1]] = value
    return data
