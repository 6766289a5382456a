"""One hardened YAML loader for every YAML input: knot files, config files, ``--set`` values.

:func:`load` reads one YAML 1.1 document with the semantics of PyYAML's
``SafeLoader`` and returns only plain data: ``dict``, ``list``, ``str``,
``int``, ``float``, ``bool`` and ``None``.  It builds that data straight from
the parser's event stream (libyaml's C parser when PyYAML was built with it,
else PyYAML's pure-Python parser), without recursion, so it can refuse a bad
document as soon as the offending event arrives:

* alias bombs ("billion laughs"): the document's size is counted as if every
  alias were expanded (each anchor's expanded size is remembered, so the count
  is linear in the text) and refused beyond :data:`MAX_NODES`; at most
  :data:`MAX_ALIASES` aliases are accepted, and an alias inside its own
  anchor (a recursive structure) is refused;
* nesting deeper than :data:`MAX_DEPTH` levels, aliases expanded included;
* a second document with content (empty ones after the first, like the
  trailing ``---`` that ``ros2 topic echo`` prints, are ignored);
* a key given twice in one mapping, including two ``<<`` merge keys and
  keys Python takes as equal (``1`` and ``true``); the message names the key
  and both lines.  Keys that cannot be dictionary keys (a list, a mapping)
  are refused too;
* explicit tags that do not make plain data: ``!!int abc``, ``!!binary``,
  ``!!set``, ``!!python/object``, ``!foo``, ...

Every refusal is an :class:`~minjerk_cli.errors.InputError` whose message is
one line of at most 300 characters::

    knots.yaml: invalid YAML: line 7, column 3: knots[2]: duplicate key 'x' (first on line 5)

Where the result differs from ``yaml.safe_load``:

* Timestamps are read as text: ``2020-01-01`` is the string ``'2020-01-01'``,
  not a ``datetime.date`` (the callers want numbers, strings, lists and
  mappings).  An explicit ``!!timestamp`` must still be a valid date or time.
* ``!!binary``, ``!!set``, ``!!omap`` and ``!!pairs`` are refused (they make
  bytes, sets and tuples), as is ``!!null`` on anything but a null.
* A bare ``<<`` or ``=`` outside a mapping key is the string ``'<<'`` or
  ``'='``; the merge key ``<<:`` itself works as in ``SafeLoader``.

As in ``SafeLoader``, an alias gives the very object of its anchor: nothing is
copied, which is what keeps an alias bomb cheap to refuse, so a caller that
changes the data in place should copy it first.

Values quoted in messages are shown by :func:`minjerk_cli.messages.brief`.
"""

from __future__ import annotations

import re
from functools import lru_cache
from types import SimpleNamespace
from typing import Any

from minjerk_cli.errors import InputError
from minjerk_cli.messages import brief, clip

__all__ = ["MAX_ALIASES", "MAX_DEPTH", "MAX_NODES", "load"]

#: Deepest nesting of lists and mappings accepted, counting the levels an
#: alias brings in.  Knot and config files use three or four levels; code that
#: walks the data recursively (copying, validating, dumping) stays far from
#: Python's recursion limit.
MAX_DEPTH = 64

#: Most aliases (``*name``) accepted in one document.  Each alias is cheap
#: here, but the count bounds the work of any consumer that walks the data.
MAX_ALIASES = 10_000

#: Most nodes (scalars, lists and mappings) in one document, counted as if
#: every alias were replaced by a copy of its anchor.  A billion-laughs
#: document of a few hundred bytes expands to 10**9 nodes; a 10**4-knot table
#: of six joints has about 7 * 10**4.
MAX_NODES = 1_000_000

# All three limits are read on every call, so a caller (or a test) may change
# them at run time.

_MAX_LINE = 300           # the whole error message
_MAX_SOURCE = 100         # the file name (or option) at its start
_MAX_PATH = 60            # the key path, e.g. knots[3].x
_MAX_PROBLEM = 200        # the problem (the values quoted in it are already brief)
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


# ---------------------------------------------------------------------------
# load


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


class _Refusal(Exception):
    """Internal: a problem at an event, turned into an InputError by :func:`load`."""

    def __init__(self, event, problem: str) -> None:
        super().__init__(problem)
        self.event = event
        self.problem = problem


def load(text: str, source: str, *, what: str = "YAML") -> object:
    """Parse one YAML document into plain data, refusing anything unsafe with one line.

    Parameters
    ----------
    text : str
        The document (already decoded; a leading byte-order mark is ignored).
    source : str
        Where the text came from (a file name, ``--set``), at the start of
        every message.
    what : str, optional
        What the text is, for the message: ``"{source}: invalid {what}: ..."``.

    Returns
    -------
    object
        ``None`` for an empty document, else a ``dict``, ``list``, ``str``,
        ``int``, ``float``, ``bool`` or ``None``, containing only those.
        Dates and times are returned as their text (see the module notes).

    Raises
    ------
    InputError
        For a syntax error, a second document that is not empty, an alias bomb (more than
        :data:`MAX_NODES` nodes once expanded, more than :data:`MAX_ALIASES`
        aliases, a recursive alias), nesting deeper than :data:`MAX_DEPTH`, a
        duplicate or unhashable key, or a tag that does not make plain data.
        The message is one line of at most 300 characters:
        ``"{source}: invalid {what}: line L, column C: [key path: ]problem"``.
    TypeError
        If ``text`` is not a ``str`` (a programming error, not bad input).

    Examples
    --------
    >>> load("joints: [j1, j2]\\nsample_period: 0.01\\n", "knots.yaml")
    {'joints': ['j1', 'j2'], 'sample_period': 0.01}
    >>> load("home: &h [0, 0]\\nknots: [*h, [10, 5], *h]", "knots.yaml")["knots"]
    [[0, 0], [10, 5], [0, 0]]
    >>> load("a: 1\\nb: 2\\na: 3\\n", "cfg.yaml")
    Traceback (most recent call last):
    ...
    minjerk_cli.errors.InputError: cfg.yaml: invalid YAML: line 3, column 1: duplicate key 'a' (first on line 1)
    >>> load("step: !!float fast", "--set", what="value")
    Traceback (most recent call last):
    ...
    minjerk_cli.errors.InputError: --set: invalid value: line 1, column 7: step: cannot read 'fast' as !!float
    """
    if not isinstance(text, str):
        raise TypeError(f"load() needs the document as str, not {type(text).__name__}")
    y = _yaml()
    try:
        try:
            parser = y.parser_class(text)
        except UnicodeEncodeError as exc:
            # Lone surrogates (bytes decoded with errors="surrogateescape") cannot reach libyaml.
            bad = text[exc.start]
            problem = f"unacceptable character {bad!r}: not valid Unicode"
            raise _located(source, what, text, exc.start, problem) from None
        return _build(parser, y)
    except _Refusal as exc:
        mark = exc.event.start_mark if exc.event is not None else None
        raise _message(source, what, mark, exc.problem) from None
    except y.reader_error as exc:
        # libyaml gives the byte offset in the UTF-8 text, PyYAML the character offset
        index = exc.position
        if y.byte_offsets and not text.isascii():
            index = len(text.encode("utf-8")[:index].decode("utf-8", errors="ignore"))
        char = chr(exc.character) if isinstance(exc.character, int) else exc.character
        raise _located(source, what, text, index, f"unacceptable character {char!r}: {exc.reason}") from None
    except y.marked_error as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "invalid document"
        if exc.context and exc.problem and exc.context_mark is not None:
            problem = f"{problem} ({exc.context} from line {exc.context_mark.line + 1})"
        raise _message(source, what, mark, problem) from None
    except y.yaml_error as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise _message(source, what, None, first) from None


def _located(source: str, what: str, text: str, index: int, problem: str) -> InputError:
    mark = SimpleNamespace(line=text.count("\n", 0, index), column=index - (text.rfind("\n", 0, index) + 1))
    return _message(source, what, mark, problem)


def _message(source: str, what: str, mark, problem: str) -> InputError:
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    head = f"{clip(str(source), _MAX_SOURCE)}: invalid {clip(str(what), 40)}"
    line = f"{head}: {where}{clip(problem, _MAX_PROBLEM)}"
    return InputError(clip(line, _MAX_LINE))


@lru_cache(maxsize=1)
def _yaml() -> SimpleNamespace:
    """PyYAML's parser and error types, imported on first use (``minjerk --help`` does not need them)."""
    import yaml
    from yaml import events
    from yaml.constructor import SafeConstructor
    from yaml.resolver import Resolver

    try:
        from yaml.cyaml import CParser as parser_class

        byte_offsets = True
    except ImportError:  # PyYAML built without libyaml
        parser_class, byte_offsets = _pure_python_parser(), False
    # Resolution tables by first character, copied once: the YAML 1.1 rules of SafeLoader.
    resolvers: dict[str, tuple] = {}
    wildcard = tuple(Resolver.yaml_implicit_resolvers.get(None, ()))
    for first, pairs in Resolver.yaml_implicit_resolvers.items():
        if first is not None:
            resolvers[first] = tuple(pairs) + wildcard
    return SimpleNamespace(
        parser_class=parser_class, byte_offsets=byte_offsets, events=events,
        resolvers=resolvers, wildcard=wildcard,
        timestamp_regexp=SafeConstructor.timestamp_regexp, constructor=SafeConstructor(),
        reader_error=yaml.reader.ReaderError, marked_error=yaml.MarkedYAMLError, yaml_error=yaml.YAMLError,
    )


def _pure_python_parser():
    from yaml.parser import Parser
    from yaml.reader import Reader
    from yaml.scanner import Scanner

    class PurePythonParser(Reader, Scanner, Parser):
        def __init__(self, stream):
            Reader.__init__(self, stream)
            Scanner.__init__(self)
            Parser.__init__(self)

    return PurePythonParser


def _build(parser, y) -> object:
    """Turn the event stream into data, checking every limit as the events arrive."""
    ev = y.events
    scalar_event, alias_event = ev.ScalarEvent, ev.AliasEvent
    seq_start, map_start = ev.SequenceStartEvent, ev.MappingStartEvent
    seq_end, map_end = ev.SequenceEndEvent, ev.MappingEndEvent
    doc_start, doc_end, stream_end = ev.DocumentStartEvent, ev.DocumentEndEvent, ev.StreamEndEvent
    resolvers, wildcard = y.resolvers, y.wildcard
    max_depth, max_aliases, max_nodes = MAX_DEPTH, MAX_ALIASES, MAX_NODES
    get_event = parser.get_event

    stack: list[_Frame] = []
    anchors: dict[str, tuple] = {}     # finished anchors: name -> (value, expanded nodes, height)
    open_anchors: set[str] = set()     # anchors whose collection is still being read
    total = 0                          # nodes so far, aliases expanded
    aliases = 0
    root: Any = None
    first_document = None
    extra_document = None              # the start of a document after the first, if reading one
    while True:
        event = get_event()
        kind = event.__class__
        if extra_document is not None and kind is not doc_end and kind is not doc_start and kind is not stream_end:
            # `ros2 topic echo` ends each message with "---": an empty document after it is harmless
            if not (kind is scalar_event and event.value == "" and event.tag is None
                    and event.anchor is None and event.implicit[0]):
                raise _Refusal(extra_document, "expected a single document, but found another "
                                               f"(the first began on line {first_document.start_mark.line + 1})")
            continue
        if kind is scalar_event:
            total += 1
            if total > max_nodes:
                raise _too_many_nodes(event, max_nodes)
            value = event.value
            tag = event.tag
            if tag is None or tag == "!":
                tag = _STR
                if event.implicit[0]:
                    for candidate, regexp in resolvers.get(value[:1], wildcard):
                        if regexp.match(value):
                            # an implicit date stays text, unchecked: only !!timestamp promises a date
                            tag = candidate if candidate != _TIMESTAMP else _STR
                            break
            if tag != _STR:
                value = _scalar(tag, value, event, y, stack)
            if event.anchor is not None:
                _check_anchor(event, anchors, open_anchors, stack)
                anchors[event.anchor] = (value, 1, 0)
        elif kind is seq_start or kind is map_start:
            total += 1
            if total > max_nodes:
                raise _too_many_nodes(event, max_nodes)
            is_map = kind is map_start
            tag = event.tag
            if tag is not None and tag != "!" and tag != (_MAP if is_map else _SEQ):
                raise _Refusal(event, _path_prefix(stack) + _tag_problem(tag, "a mapping" if is_map else "a list"))
            if len(stack) >= max_depth:
                raise _Refusal(event, f"nested deeper than {max_depth} levels")
            anchor = event.anchor
            if anchor is not None:
                _check_anchor(event, anchors, open_anchors, stack)
                open_anchors.add(anchor)
            stack.append(_Frame({} if is_map else [], is_map, anchor, total - 1, event, len(stack) + 1))
            continue
        elif kind is seq_end or kind is map_end:
            frame = stack.pop()
            value = frame.obj
            if frame.merges:
                value = _merged(frame, stack)
            event = frame.event
            if stack and frame.deep > stack[-1].deep:
                stack[-1].deep = frame.deep
            if frame.anchor is not None:
                open_anchors.discard(frame.anchor)
                anchors[frame.anchor] = (value, total - frame.start_total, frame.deep - frame.depth + 1)
        elif kind is alias_event:
            aliases += 1
            if aliases > max_aliases:
                raise _Refusal(event, f"more than {max_aliases} aliases")
            entry = anchors.get(event.anchor)
            if entry is None:
                name = clip(event.anchor, 40)
                if event.anchor in open_anchors:
                    raise _Refusal(event, _path_prefix(stack) + f"alias *{name} is inside its own anchor "
                                                                "(a recursive structure)")
                raise _Refusal(event, _path_prefix(stack) + f"found undefined alias *{name}")
            value, size, height = entry
            total += size
            if total > max_nodes:
                raise _too_many_nodes(event, max_nodes)
            if height:
                if len(stack) + height > max_depth:
                    raise _Refusal(event, f"nested deeper than {max_depth} levels once alias "
                                          f"*{clip(event.anchor, 40)} is expanded")
                if stack and len(stack) + height > stack[-1].deep:
                    stack[-1].deep = len(stack) + height
        elif kind is doc_start:
            if first_document is None:
                first_document = event
            else:
                extra_document = event
            continue
        elif kind is stream_end:
            return root
        else:  # stream start, document end
            continue

        # Place the finished value in its parent.
        if not stack:
            root = value.text if value.__class__ is _MergeKey else value
            continue
        frame = stack[-1]
        if not frame.is_map:
            frame.obj.append(value.text if value.__class__ is _MergeKey else value)
        elif frame.key is _NOTHING:
            lines = frame.lines
            try:
                first = lines.get(value)
            except TypeError:
                raise _Refusal(event, _path_prefix(stack) + f"a mapping key must be a scalar, not {_kind(value)} "
                                      f"{brief(value, 40)}") from None
            if first is not None:
                shown = "'<<'" if value.__class__ is _MergeKey else brief(value, 40)
                here = f"line {first.line + 1}"
                if first.line == event.start_mark.line:
                    here += f", column {first.column + 1}"
                raise _Refusal(event, _path_prefix(stack) + f"duplicate key {shown} (first on {here})")
            lines[value] = event.start_mark
            frame.key = value
        else:
            key = frame.key
            frame.key = _NOTHING
            if key.__class__ is _MergeKey:
                if frame.merges is None:
                    frame.merges = []
                frame.merges.append((value, event))
            else:
                frame.obj[key] = value.text if value.__class__ is _MergeKey else value


def _scalar(tag: str, text: str, event, y, stack) -> Any:
    """The value of a scalar whose tag is not str (resolved or explicit)."""
    if tag == _INT or tag == _FLOAT:
        if len(text) > _MAX_NUMBER_CHARS:
            raise _Refusal(event, _path_prefix(stack) + f"number {brief(text, 40)} is too long")
        try:
            return _yaml_int(text) if tag == _INT else _yaml_float(text)
        except (ArithmeticError, LookupError, TypeError, ValueError, AttributeError):
            raise _Refusal(event, _path_prefix(stack) + f"cannot read {brief(text, 40)} as {_tag_name(tag)}") from None
    if tag == _BOOL:
        value = _BOOLS.get(text.lower())
        if value is None:
            raise _Refusal(event, _path_prefix(stack) + f"cannot read {brief(text, 40)} as !!bool")
        return value
    if tag == _NULL:
        if text not in _NULLS:
            raise _Refusal(event, _path_prefix(stack) + f"cannot read {brief(text, 40)} as !!null")
        return None
    if tag == _TIMESTAMP:
        _check_timestamp(text, event, y, stack)
        return text
    if tag == _MERGE_TAG:
        return _MergeKey(text)
    if tag == _VALUE_TAG:
        return text
    raise _Refusal(event, _path_prefix(stack) + _tag_problem(tag, "a scalar"))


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
        raise _Refusal(event, _path_prefix(stack) + f"cannot read {brief(text, 40)} as !!timestamp: {problem}")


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
            raise _Refusal(event, _path_prefix(stack) + "the merge key << needs a mapping or a list of "
                                  f"mappings, not {brief(value, 40)}")
    result.update(frame.obj)
    return result


def _check_anchor(event, anchors: dict, open_anchors: set, stack) -> None:
    if event.anchor in anchors or event.anchor in open_anchors:
        raise _Refusal(event, _path_prefix(stack) + f"anchor &{clip(event.anchor, 40)} is defined twice")


def _too_many_nodes(event, max_nodes: int) -> _Refusal:
    return _Refusal(event, f"document too large: more than {max_nodes} nodes once aliases are expanded")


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
