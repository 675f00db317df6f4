"""YAML as every reader here takes it, in one place: plain data, bounded, one line
per mistake.

Refused before anything is built: anchors, aliases and merge keys (an alias bomb
of 10^7 leaves took minutes), tags other than the plain scalar ones, nesting
deeper than :data:`MAX_DEPTH` (thousands of levels ended PyYAML in a
RecursionError), integers of more than :data:`MAX_INT_DIGITS` digits (a 400-digit
one overflowed the float it became), lone surrogates (a name that cannot be
printed) and control characters (an escape sequence that clears the terminal or
forges a line of output), repeated keys (PyYAML keeps the last silently). Numbers resolve as in
YAML 1.2 and as ROS's own parameter parser reads them: ``5e-1`` is a float, not
the string PyYAML 1.1 makes of it.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from .errors import InputError

#: The deepest nesting a data file of ours needs (a params file: node, ros__parameters,
#: a list) with room to spare.
MAX_DEPTH = 32
#: The longest integer taken: int64 has 19 digits.
MAX_INT_DIGITS = 19
#: Explicit scalar tags a file may use (``!!float 50``); anything else is refused.
PLAIN_TAGS = {f"tag:yaml.org,2002:{t}" for t in ("str", "int", "float", "bool", "null")}
_INT = "tag:yaml.org,2002:int"
_SURROGATE = re.compile("[\ud800-\udfff]")
#: C0 and C1 control characters but tab and line ends: a terminal acts on them.
_CONTROL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f]")


class Loader(yaml.SafeLoader):
    """PyYAML's SafeLoader with YAML 1.2 floats and repeated keys refused."""


Loader.add_implicit_resolver(  # 5e-1, 1E3: floats (YAML 1.1 wants a dot)
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)$"), list("-+0123456789"))


def _unique_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict:
    seen: dict[object, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node)
        try:
            hash(key)
        except TypeError:
            raise InputError("a key must be a plain value, not a list or a mapping",
                             line=key_node.start_mark.line + 1) from None
        if key in seen:
            raise InputError(f"duplicate key {key!r} (first on line {seen[key] + 1})",
                             line=key_node.start_mark.line + 1, field=str(key))
        seen[key] = key_node.start_mark.line
    return loader.construct_mapping(node)


Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)
_RESOLVER = Loader("")


def check_events(text: str, source: str | Path | None) -> None:
    """Refuse, naming the line, what no data file of ours needs and a hostile one
    uses (see the module docstring)."""
    depth = 0
    try:
        for event in yaml.parse(text, Loader=Loader):
            line = event.start_mark.line + 1 if event.start_mark else None
            if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
                raise InputError("YAML anchors and aliases (&name, *name) are not taken here",
                                 source=source, line=line)
            tag = getattr(event, "tag", None)
            if tag not in (None, "!") and not (isinstance(event, yaml.ScalarEvent)
                                               and tag in PLAIN_TAGS):
                raise InputError(f"YAML tag {tag!r} is not taken here", source=source,
                                 line=line)
            if isinstance(event, yaml.CollectionStartEvent):
                depth += 1
                if depth > MAX_DEPTH:
                    raise InputError(f"nested deeper than {MAX_DEPTH} levels",
                                     source=source, line=line)
            elif isinstance(event, yaml.CollectionEndEvent):
                depth -= 1
            elif isinstance(event, yaml.ScalarEvent):
                _check_scalar(event, source, line)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        raise InputError(f"invalid YAML: {exc.problem or exc.context}", source=source,
                         line=mark.line + 1 if mark is not None else None) from None
    except yaml.YAMLError as exc:
        raise InputError(f"invalid YAML: {exc}", source=source) from None


def _check_scalar(event: yaml.ScalarEvent, source: str | Path | None, line: int | None) -> None:
    value = event.value
    if _SURROGATE.search(value):
        raise InputError("a lone surrogate (\\ud800-\\udfff) is not text", source=source,
                         line=line)
    if (bad := _CONTROL.search(value)) is not None:
        raise InputError(f"a control character ({bad.group()!r}) in text: a terminal would "
                         "act on it", source=source, line=line)
    if event.style is None and value == "<<":
        raise InputError("YAML merge keys (<<) are not taken here", source=source, line=line)
    plain = event.style is None and event.tag in (None, "!")
    tag = _RESOLVER.resolve(yaml.ScalarNode, value, (True, False)) if plain else event.tag
    if tag == _INT and len(value.lstrip("+-").replace("_", "")) > MAX_INT_DIGITS:
        raise InputError(f"an integer of {len(value)} digits is beyond any value here "
                         f"(at most {MAX_INT_DIGITS})", source=source, line=line)


def _marked(exc: yaml.YAMLError | InputError, source: str | Path | None) -> InputError:
    if isinstance(exc, InputError):
        return InputError(exc.reason, source=source, line=exc.line, field=exc.field)
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    reason = getattr(exc, "problem", None) or getattr(exc, "context", None) or str(exc)
    return InputError(f"invalid YAML: {reason}", source=source,
                      line=mark.line + 1 if mark is not None else None)


def load_yaml(text: str, source: str | Path | None) -> Any:
    """The data of a YAML text, checked (:func:`check_events`); None if empty."""
    check_events(text, source)
    try:
        return yaml.load(text, Loader=Loader)
    except (yaml.YAMLError, InputError) as exc:
        raise _marked(exc, source) from None


def compose_yaml(text: str, source: str | Path | None) -> yaml.Node | None:
    """The node tree of a YAML text, checked (:func:`check_events`), for readers that
    name the line of each value."""
    check_events(text, source)
    try:
        return yaml.compose(text, Loader=Loader)
    except yaml.YAMLError as exc:
        raise _marked(exc, source) from None


def construct(node: yaml.Node) -> Any:
    """The Python value of a composed node (ValueError/TypeError for a bad one)."""
    return Loader("").construct_object(node, deep=True)
