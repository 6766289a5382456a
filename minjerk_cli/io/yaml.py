"""One hardened YAML loader for every YAML input: knot files, config files, ``--set`` values.

:func:`load` reads one YAML 1.1 document with the semantics of PyYAML's
``SafeLoader`` and returns only plain data: ``dict``, ``list``, ``str``,
``int``, ``float``, ``bool`` and ``None``.  It builds that data straight from
the parser's event stream (libyaml's C parser when PyYAML was built with it,
else PyYAML's pure-Python parser), without recursion
(:mod:`minjerk_cli.io.yaml_build`), so it can refuse a bad document as soon as
the offending event arrives:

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

from functools import lru_cache
from types import SimpleNamespace

from minjerk_cli.errors import InputError
from minjerk_cli.io.yaml_build import Refusal, build
from minjerk_cli.messages import clip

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
_MAX_PROBLEM = 200        # the problem (the values quoted in it are already brief)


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
        return build(parser, y, max_depth=MAX_DEPTH, max_aliases=MAX_ALIASES, max_nodes=MAX_NODES)
    except Refusal as exc:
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

