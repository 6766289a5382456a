"""The event-stream builder behind :func:`minjerk_cli.io.yaml.load`: plain data, every limit checked per event.

:func:`build` reads the parser's events one at a time, without recursion, and
keeps one :class:`_Frame` per list or mapping being read.  It raises
:class:`Refusal` at the offending event; :func:`minjerk_cli.io.yaml.load`
turns that into the one-line :class:`~minjerk_cli.errors.InputError`.  The
limits come from the caller on every call, so changing them in
:mod:`minjerk_cli.io.yaml` takes effect at once.
"""

from __future__ import annotations

import re
from typing import Any

from minjerk_cli.messages import brief, clip

__all__ = ["Refusal", "build"]

_MAX_PATH = 60            # the key path, e.g. knots[3].x
# Python refuses to parse longer decimal integers (sys.int_info.default_max_str_digits);
# the same bound keeps YAML's base-60 integers (1:2:3:...) from costing quadratic time.
_MAX_NUMBER_CHARS = 4300

_T = "tag:yaml.org,2002:"
_STR, _INT, _FLOAT, _BOOL, _NULL = _T + "str", _T + "int", _T + "float", _T + "bool", _T + "null"
_TIMESTAMP, _MERGE_TAG, _VALUE_TAG = _T + "timestamp", _T + "merge", _T + "value"
_SEQ, _MAP = _T + "seq", _T + "map"
# Tags SafeLoader knows that make something other than plain data.
_NOT_PLAIN = {_T + "binary": "bytes", _T + "set": "a set",
              _T + "omap": "a list of pairs", _T + "pairs": "a list of pairs"}


_NOTHING = object()


class _MergeKey:
    """The ``<<`` merge key; every instance is the same mapping key (so two are duplicates)."""

    __slots__ = ("text",)

    def __init__(self, text: str) -> None:
        self.text = text

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _MergeKey)

    def __hash__(self) -> int:
        return hash(_MergeKey)

    def __repr__(self) -> str:
        return repr(self.text)


class _Frame:
    """A list or mapping being built."""

    __slots__ = ("obj", "is_map", "key", "lines", "merges", "anchor", "start_total", "event", "depth", "deep")

    def __init__(self, obj, is_map, anchor, start_total, event, depth):
        self.obj = obj
        self.is_map = is_map
        self.key = _NOTHING       # a mapping's key waiting for its value
        self.lines = {} if is_map else None   # key -> where it was, for duplicates
        self.merges = None        # [(value, event)] of the mapping's << keys
        self.anchor = anchor
        self.start_total = start_total
        self.event = event        # the start event: where the collection begins
        self.depth = depth        # 1 for the root collection
        self.deep = depth         # the deepest level reached inside, aliases expanded


class Refusal(Exception):
    """A problem at an event, turned into an InputError by :func:`minjerk_cli.io.yaml.load`."""

    def __init__(self, event, problem: str) -> None:
        super().__init__(problem)
        self.event = event
        self.problem = problem


def build(parser, y, *, max_depth: int, max_aliases: int, max_nodes: int) -> object:
    """Turn the event stream into data, checking every limit as the events arrive.

    ``y`` is the PyYAML machinery of :func:`minjerk_cli.io.yaml._yaml`; the
    limits are those of :mod:`minjerk_cli.io.yaml`.  Raises :class:`Refusal`.
    """
    return _Builder(y, max_depth, max_aliases, max_nodes).run(parser.get_event)


class _Builder:
    """One document being built: a handler per kind of event, and the loop that places what they finish.

    A handler checks its event against the limits and returns the finished
    value (a scalar, an alias's object, a closed list or mapping); the loop in
    :meth:`run` puts it in its parent.  Dispatch is an if/elif on the event's
    class, scalars first: they are most of the events.
    """

    __slots__ = ("y", "resolvers", "wildcard", "scalar_event", "map_start", "max_depth", "max_aliases", "max_nodes",
                 "stack", "anchors", "open_anchors", "total", "aliases", "root", "first_document", "extra_document")

    def __init__(self, y, max_depth: int, max_aliases: int, max_nodes: int) -> None:
        self.y = y
        self.resolvers, self.wildcard = y.resolvers, y.wildcard
        self.scalar_event, self.map_start = y.events.ScalarEvent, y.events.MappingStartEvent
        self.max_depth, self.max_aliases, self.max_nodes = max_depth, max_aliases, max_nodes
        self.stack: list[_Frame] = []
        self.anchors: dict[str, tuple] = {}     # finished anchors: name -> (value, expanded nodes, height)
        self.open_anchors: set[str] = set()     # anchors whose collection is still being read
        self.total = 0                          # nodes so far, aliases expanded
        self.aliases = 0
        self.root: Any = None
        self.first_document = None
        self.extra_document = None              # the start of a document after the first, if reading one

    def run(self, get_event) -> object:
        """Read the events to the end of the stream; the data of the first document."""
        ev = self.y.events
        scalar_event, alias_event = ev.ScalarEvent, ev.AliasEvent
        seq_start, map_start = ev.SequenceStartEvent, ev.MappingStartEvent
        seq_end, map_end = ev.SequenceEndEvent, ev.MappingEndEvent
        doc_start, doc_end, stream_end = ev.DocumentStartEvent, ev.DocumentEndEvent, ev.StreamEndEvent
        scalar, alias, start, end = self.scalar, self.alias, self.start, self.end
        stack = self.stack
        extra_document = None
        while True:
            event = get_event()
            kind = event.__class__
            if extra_document is not None and kind is not doc_end and kind is not doc_start and kind is not stream_end:
                self.after_first(event)
                continue
            if kind is scalar_event:
                value = scalar(event)
            elif kind is seq_start or kind is map_start:
                start(event)
                continue
            elif kind is seq_end or kind is map_end:
                value, event = end()
            elif kind is alias_event:
                value = alias(event)
            elif kind is doc_start:
                self.document(event)
                extra_document = self.extra_document
                continue
            elif kind is stream_end:
                return self.root
            else:  # stream start, document end
                continue
            # place the finished value in its parent
            if not stack:
                self.root = value.text if value.__class__ is _MergeKey else value
                continue
            frame = stack[-1]
            if not frame.is_map:
                frame.obj.append(value.text if value.__class__ is _MergeKey else value)
            elif frame.key is _NOTHING:
                _add_key(frame, value, event, stack)
            else:
                _add_value(frame, value, event)

    def after_first(self, event) -> None:
        """An event inside a document after the first: refused unless that document is empty."""
        # `ros2 topic echo` ends each message with "---": an empty document after it is harmless
        if not (event.__class__ is self.scalar_event and event.value == "" and event.tag is None
                and event.anchor is None and event.implicit[0]):
            raise Refusal(self.extra_document, "expected a single document, but found another "
                                               f"(the first began on line {self.first_document.start_mark.line + 1})")

    def document(self, event) -> None:
        """A document begins: remembered, the first for messages, a later one to refuse its content."""
        if self.first_document is None:
            self.first_document = event
        else:
            self.extra_document = event

    def scalar(self, event) -> Any:
        """A scalar's value, its tag resolved by SafeLoader's rules (see :func:`_scalar`)."""
        self.total += 1
        if self.total > self.max_nodes:
            raise _too_many_nodes(event, self.max_nodes)
        value = event.value
        tag = event.tag
        if tag is None or tag == "!":
            tag = _STR
            if event.implicit[0]:
                for candidate, regexp in self.resolvers.get(value[:1], self.wildcard):
                    if regexp.match(value):
                        # an implicit date stays text, unchecked: only !!timestamp promises a date
                        tag = candidate if candidate != _TIMESTAMP else _STR
                        break
        if tag != _STR:
            value = _scalar(tag, value, event, self.y, self.stack)
        if event.anchor is not None:
            _check_anchor(event, self.anchors, self.open_anchors, self.stack)
            self.anchors[event.anchor] = (value, 1, 0)
        return value

    def start(self, event) -> None:
        """A list or mapping begins: a new frame on the stack."""
        self.total += 1
        if self.total > self.max_nodes:
            raise _too_many_nodes(event, self.max_nodes)
        stack = self.stack
        is_map = event.__class__ is self.map_start
        tag = event.tag
        if tag is not None and tag != "!" and tag != (_MAP if is_map else _SEQ):
            raise Refusal(event, _path_prefix(stack) + _tag_problem(tag, "a mapping" if is_map else "a list"))
        if len(stack) >= self.max_depth:
            raise Refusal(event, f"nested deeper than {self.max_depth} levels")
        anchor = event.anchor
        if anchor is not None:
            _check_anchor(event, self.anchors, self.open_anchors, stack)
            self.open_anchors.add(anchor)
        stack.append(_Frame({} if is_map else [], is_map, anchor, self.total - 1, event, len(stack) + 1))

    def end(self) -> tuple:
        """A list or mapping ends: its value, and its start event, where a duplicate-key message points."""
        stack = self.stack
        frame = stack.pop()
        value = frame.obj
        if frame.merges:
            value = _merged(frame, stack)
        if stack and frame.deep > stack[-1].deep:
            stack[-1].deep = frame.deep
        if frame.anchor is not None:
            self.open_anchors.discard(frame.anchor)
            self.anchors[frame.anchor] = (value, self.total - frame.start_total, frame.deep - frame.depth + 1)
        return value, frame.event

    def alias(self, event) -> Any:
        """``*name``: its anchor's very object, counted and nested as if it were copied here."""
        self.aliases += 1
        if self.aliases > self.max_aliases:
            raise Refusal(event, f"more than {self.max_aliases} aliases")
        stack = self.stack
        entry = self.anchors.get(event.anchor)
        if entry is None:
            name = clip(event.anchor, 40)
            if event.anchor in self.open_anchors:
                raise Refusal(event, _path_prefix(stack) + f"alias *{name} is inside its own anchor "
                                                           "(a recursive structure)")
            raise Refusal(event, _path_prefix(stack) + f"found undefined alias *{name}")
        value, size, height = entry
        self.total += size
        if self.total > self.max_nodes:
            raise _too_many_nodes(event, self.max_nodes)
        if height:
            if len(stack) + height > self.max_depth:
                raise Refusal(event, f"nested deeper than {self.max_depth} levels once alias "
                                     f"*{clip(event.anchor, 40)} is expanded")
            if stack and len(stack) + height > stack[-1].deep:
                stack[-1].deep = len(stack) + height
        return value


def _add_value(frame: _Frame, value, event) -> None:
    """The value of a mapping's waiting key; the values of ``<<`` keys are merged when the mapping ends."""
    key = frame.key
    frame.key = _NOTHING
    if key.__class__ is _MergeKey:
        if frame.merges is None:
            frame.merges = []
        frame.merges.append((value, event))
    else:
        frame.obj[key] = value.text if value.__class__ is _MergeKey else value


def _add_key(frame: _Frame, value, event, stack: list[_Frame]) -> None:
    """A mapping's next key, refused if it cannot be a key or was given before."""
    lines = frame.lines
    try:
        first = lines.get(value)
    except TypeError:
        raise Refusal(event, _path_prefix(stack) + f"a mapping key must be a scalar, not {_kind(value)} "
                                                   f"{brief(value, 40)}") from None
    if first is not None:
        shown = "'<<'" if value.__class__ is _MergeKey else brief(value, 40)
        here = f"line {first.line + 1}"
        if first.line == event.start_mark.line:
            here += f", column {first.column + 1}"
        raise Refusal(event, _path_prefix(stack) + f"duplicate key {shown} (first on {here})")
    lines[value] = event.start_mark
    frame.key = value


def _scalar(tag: str, text: str, event, y, stack) -> Any:
    """The value of a scalar whose tag is not str (resolved or explicit)."""
    if tag == _INT or tag == _FLOAT:
        if len(text) > _MAX_NUMBER_CHARS:
            raise Refusal(event, _path_prefix(stack) + f"number {brief(text, 40)} is too long")
        try:
            return _yaml_int(text) if tag == _INT else _yaml_float(text)
        except (ArithmeticError, LookupError, TypeError, ValueError, AttributeError):
            raise Refusal(event, _path_prefix(stack) + f"cannot read {brief(text, 40)} as {_tag_name(tag)}") from None
    if tag == _BOOL:
        value = _BOOLS.get(text.lower())
        if value is None:
            raise Refusal(event, _path_prefix(stack) + f"cannot read {brief(text, 40)} as !!bool")
        return value
    if tag == _NULL:
        if text not in _NULLS:
            raise Refusal(event, _path_prefix(stack) + f"cannot read {brief(text, 40)} as !!null")
        return None
    if tag == _TIMESTAMP:
        _check_timestamp(text, event, y, stack)
        return text
    if tag == _MERGE_TAG:
        return _MergeKey(text)
    if tag == _VALUE_TAG:
        return text
    raise Refusal(event, _path_prefix(stack) + _tag_problem(tag, "a scalar"))


# SafeConstructor's rules, without building a node per scalar.
_BOOLS = {"yes": True, "no": False, "true": True, "false": False, "on": True, "off": False}
_NULLS = frozenset(("", "~", "null", "Null", "NULL"))
_INF = float("inf")
# SafeLoader returns one NaN object, so two .nan keys are the same key; so do we.
_NAN = float("nan")


def _yaml_int(text: str) -> int:
    value = text.replace("_", "")
    sign = -1 if value[0] == "-" else 1
    if value[0] in "+-":
        value = value[1:]
    if value == "0":
        return 0
    if value.startswith("0b"):
        return sign * int(value[2:], 2)
    if value.startswith("0x"):
        return sign * int(value[2:], 16)
    if value[0] == "0":
        return sign * int(value, 8)
    if ":" in value:  # base 60: 1:30 is 90
        result = 0
        for part in value.split(":"):
            result = result * 60 + int(part)
        return sign * result
    return sign * int(value)


def _yaml_float(text: str) -> float:
    value = text.replace("_", "").lower()
    sign = -1 if value[0] == "-" else 1
    if value[0] in "+-":
        value = value[1:]
    if value == ".inf":
        return sign * _INF
    if value == ".nan":
        return _NAN
    if ":" in value:  # base 60, summed from the last part like SafeConstructor (same rounding)
        digits = [float(part) for part in value.split(":")]
        digits.reverse()
        base, result = 1, 0.0
        for digit in digits:
            result += digit * base
            base *= 60
        return sign * result
    return sign * float(value)


def _check_timestamp(text: str, event, y, stack) -> None:
    from yaml.nodes import ScalarNode

    problem = None
    if y.timestamp_regexp.match(text) is None:
        problem = "not a date or date-time"
    else:
        try:
            y.constructor.construct_yaml_timestamp(ScalarNode(_TIMESTAMP, text))
        except (ArithmeticError, LookupError, TypeError, ValueError, AttributeError) as exc:
            problem = clip(str(exc), 60) or "not a date or date-time"
    if problem is not None:
        raise Refusal(event, _path_prefix(stack) + f"cannot read {brief(text, 40)} as !!timestamp: {problem}")


def _merged(frame: _Frame, stack: list[_Frame]) -> dict:
    """Apply a mapping's ``<<`` keys as SafeLoader does: explicit keys win, then earlier sources."""
    result: dict = {}
    for value, event in frame.merges:
        if isinstance(value, dict):
            result.update(value)
        elif isinstance(value, list) and value and all(isinstance(item, dict) for item in value):
            for item in reversed(value):
                result.update(item)
        else:
            raise Refusal(event, _path_prefix(stack) + "the merge key << needs a mapping or a list of "
                                                       f"mappings, not {brief(value, 40)}")
    result.update(frame.obj)
    return result


def _check_anchor(event, anchors: dict, open_anchors: set, stack) -> None:
    if event.anchor in anchors or event.anchor in open_anchors:
        raise Refusal(event, _path_prefix(stack) + f"anchor &{clip(event.anchor, 40)} is defined twice")


def _too_many_nodes(event, max_nodes: int) -> Refusal:
    return Refusal(event, f"document too large: more than {max_nodes} nodes once aliases are expanded")


def _kind(value: Any) -> str:
    return "a mapping" if isinstance(value, dict) else "a list" if isinstance(value, list) else type(value).__name__


def _tag_name(tag: str) -> str:
    return "!!" + tag[len(_T):] if tag.startswith(_T) else tag


def _tag_problem(tag: str, node: str) -> str:
    name = clip(_tag_name(tag), 40)
    if tag in _NOT_PLAIN:
        return f"tag {name} is not accepted: it makes {_NOT_PLAIN[tag]}, only plain data is read"
    if tag in (_STR, _INT, _FLOAT, _BOOL, _NULL, _TIMESTAMP, _SEQ, _MAP):
        return f"tag {name} cannot be used on {node}"
    return f"unsupported tag {name}: only plain data (null, bool, int, float, str, list, mapping) is read"


_IDENTIFIER = re.compile(r"[^\W\d][\w-]*\Z")


def _path(stack: list[_Frame]) -> str:
    """The key path of the node being read, e.g. ``knots[3].x``."""
    parts: list[str] = []
    for i, frame in enumerate(stack):
        if not frame.is_map:
            parts.append(f"[{len(frame.obj)}]")
        elif frame.key is not _NOTHING:
            key = frame.key
            if isinstance(key, str) and _IDENTIFIER.match(key):
                parts.append(f".{key}" if parts else key)
            else:
                parts.append(f"[{brief(key, 30)}]")
        elif i + 1 < len(stack):
            parts.append("[(key)]")  # a list or mapping used as a key, being read
    return clip("".join(parts), _MAX_PATH)


def _path_prefix(stack: list[_Frame]) -> str:
    path = _path(stack)
    return f"{path}: " if path else ""
