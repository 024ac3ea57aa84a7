"""Strict, bounded YAML reading of input files: a size cap, a node cap, duplicate keys as errors,
YAML 1.2 numbers, anchors and aliases refused (msg_docs/limits.md); every problem is one
:class:`ScenarioError` line."""

from __future__ import annotations

import math
import re
from pathlib import Path

import yaml

from .scenario_error import ScenarioError, one_line, short

MAX_FILE_BYTES = 1_000_000  #: a scenario file is at most 1 MB
MAX_YAML_NODES = 200_000  #: YAML events (scalars, collections) in one file (10,000 obstacles)


class StrictResolver(yaml.resolver.Resolver):
    """The YAML 1.2 core schema: ``1e-3`` is a float, ``010`` is ten, ``yes``/``no``/``on``/
    ``off`` and ``1:20`` are strings, no timestamps, merge keys (``<<``) are plain keys."""

    yaml_implicit_resolvers: dict = {}


class StrictConstructor(yaml.constructor.SafeConstructor):
    """SafeConstructor where a key given twice in one mapping is an error (YAML 1.1 kept the
    last one silently) and numbers are read as YAML 1.2 writes them."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:
                continue  # unhashable: SafeConstructor reports it
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {short(key)}", key_node.start_mark
                )
        return super().construct_mapping(node, deep)

    def construct_yaml12_int(self, node):
        text = self.construct_scalar(node).replace("_", "")
        try:
            return int(text, 0) if text.lstrip("+-")[:2] in ("0x", "0o") else int(text, 10)
        except ValueError:
            raise yaml.constructor.ConstructorError(
                None, None, f"integer {short(text)} cannot be read", node.start_mark
            ) from None

    def construct_yaml12_float(self, node):
        text = self.construct_scalar(node).lower()
        if text.lstrip("+-") == ".inf":
            return -math.inf if text.startswith("-") else math.inf
        if text == ".nan":
            return math.nan
        return float(text)


StrictResolver.add_implicit_resolver(
    "tag:yaml.org,2002:null", re.compile(r"^(?:~|null|Null|NULL|)$"), ["~", "n", "N", ""]
)
StrictResolver.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)
StrictResolver.add_implicit_resolver(
    "tag:yaml.org,2002:int", re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"), list("-+0123456789")
)
StrictResolver.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
    ),
    list("-+.0123456789"),
)
StrictConstructor.add_constructor("tag:yaml.org,2002:int", StrictConstructor.construct_yaml12_int)
StrictConstructor.add_constructor("tag:yaml.org,2002:float", StrictConstructor.construct_yaml12_float)


class StrictLoader(
    yaml.reader.Reader,
    yaml.scanner.Scanner,
    yaml.parser.Parser,
    yaml.composer.Composer,
    StrictConstructor,
    StrictResolver,
):
    """The pure-Python strict loader (YAML 1.2 core schema, duplicate keys are errors, anchors
    and aliases refused, so no "billion laughs")."""

    def __init__(self, stream):
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)
        yaml.composer.Composer.__init__(self)
        StrictConstructor.__init__(self)
        StrictResolver.__init__(self)

    def compose_node(self, parent, index):
        event = self.peek_event()
        _refuse_anchor(event)
        return super().compose_node(parent, index)


if getattr(yaml, "__with_libyaml__", False):

    class StrictCLoader(yaml.cyaml.CParser, StrictConstructor, StrictResolver):
        """:class:`StrictLoader` on libyaml's parser (10x faster; aliases refused by the event scan)."""

        def __init__(self, stream):
            yaml.cyaml.CParser.__init__(self, stream)
            StrictConstructor.__init__(self)
            StrictResolver.__init__(self)

    _EVENT_LOADER, _LOADER = yaml.CSafeLoader, StrictCLoader
else:  # pragma: no cover - PyYAML without libyaml
    _EVENT_LOADER, _LOADER = yaml.SafeLoader, StrictLoader


def _refuse_anchor(event) -> None:
    """Raise on an alias or an anchored node: neither is allowed."""
    if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
        raise yaml.constructor.ConstructorError(
            None,
            None,
            f"anchors and aliases (&{event.anchor}, *{event.anchor}) are not allowed",
            event.start_mark,
        )


def _scan_events(text: str) -> None:
    """Refuse anchors, aliases and more than :data:`MAX_YAML_NODES` nodes before anything is built."""
    for count, event in enumerate(yaml.parse(text, Loader=_EVENT_LOADER)):
        _refuse_anchor(event)
        if count > MAX_YAML_NODES:
            raise yaml.constructor.ConstructorError(
                None,
                None,
                f"more than {MAX_YAML_NODES} YAML nodes (a scenario needs far fewer)",
                event.start_mark,
            )


def _yaml_message(exc: yaml.YAMLError) -> str:
    problem = getattr(exc, "problem", None) or getattr(exc, "context", None) or type(exc).__name__
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
    return f"{one_line(problem, 160)}{where}"


def load_yaml_text(text: str, source: str):
    """Parse YAML text with :class:`StrictLoader`; any problem is a one-line :class:`ScenarioError`."""
    try:
        _scan_events(text)
        return yaml.load(text, Loader=_LOADER)  # noqa: S506 - a SafeConstructor
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{source}: not valid YAML: {_yaml_message(exc)}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: not valid YAML: nested too deeply") from None


def read_text_file(path: Path, what: str = "scenario", max_bytes: int = MAX_FILE_BYTES) -> str:
    """The text of a small UTF-8 file, or a one-line :class:`ScenarioError` (missing, too large, binary)."""
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise ScenarioError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise ScenarioError(f"{what} {path} is larger than the limit of {max_bytes / 1e6:g} MB")
    if b"\x00" in data:
        raise ScenarioError(f"{what} {path} is not a text file (it holds NUL bytes)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{what} {path} is not UTF-8 text (byte {exc.start}: {data[exc.start : exc.start + 1]!r})"
        ) from None
