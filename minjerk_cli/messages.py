"""Values and lists in one-line messages: bounded, escaped, elided in the middle.

Every error and warning the project raises is one line a user reads on a
terminal or in a CI log.  A value quoted in it may come from a hostile file (a
5000-digit number, a megabyte string, escape sequences), so it is shown by
:func:`brief`, which works in bounded time for any size, and lists are shown by
:func:`names_list`, which names a few and counts the rest.
"""

from __future__ import annotations

from typing import Any

__all__ = ["MESSAGE_LIMIT", "brief", "clip", "names_list"]

#: Longest message line: the middle of a longer one is elided.
MESSAGE_LIMIT = 300

_NOTHING = object()


def brief(value: Any, limit: int = 60) -> str:
    """Show ``value`` in a one-line message: a repr of bounded length, escaped.

    Strings longer than ``limit`` keep their start and end around an ellipsis
    and say how long they were; lists, tuples, sets and mappings are cut after
    about ``limit`` characters and say how many items they had.  Control
    characters and other unprintable ones (ESC, newlines, bidi overrides) are
    escaped as in :func:`repr`, so the result is safe to print on a terminal.
    The work is bounded by ``limit``, not by the size of ``value``: a list of
    a million items or a 100 MB string costs the same as a short one.

    Parameters
    ----------
    value : object
        Any value; plain data (as :func:`minjerk_cli.io.yaml.load` returns) is rendered like
        :func:`repr`, other objects through their own repr, then cut.
    limit : int, optional
        Roughly the longest result, not counting the ``(N chars)`` or
        ``(N items)`` note; values of at least 8 are honoured.

    Returns
    -------
    str
        One line without control characters.

    Examples
    --------
    >>> brief("a" * 12345, limit=12)
    "'aaaa…aaaa' (12345 chars)"
    >>> brief("red \\x1b[31m text")
    "'red \\\\x1b[31m text'"
    >>> brief(list(range(10**6)), limit=20)
    '[0, 1, 2, 3, 4, 5, 6, …] (1000000 items)'
    >>> brief({"joints": ["j1", "j2"], "h": 0.01})
    "{'joints': ['j1', 'j2'], 'h': 0.01}"
    """
    limit = max(int(limit), 8)
    if isinstance(value, str):
        text, elided = _quoted(value, limit)
        return f"{text} ({len(value)} chars)" if elided else text
    if isinstance(value, (bytes, bytearray)):
        shown = clip(repr(bytes(value[: limit + 1])), limit)
        return shown if len(value) <= limit else f"{shown} ({len(value)} bytes)"
    text, complete = _bounded_repr(value, limit)
    if complete:
        return text
    try:
        count = len(value)
        return f"{text} ({count} item{'' if count == 1 else 's'})"
    except Exception:  # an object without a working __len__ is still shown
        return text


def _quoted(text: str, limit: int) -> tuple[str, bool]:
    """``repr(text)``, keeping only its start and end if longer than ``limit``; and whether it was cut."""
    if len(text) <= limit:
        full = repr(text)
        if len(full) <= limit:
            return full, False
    # Escape piece by piece from both ends, so a huge string costs O(limit).
    head, tail = text[:limit], text[-limit:]
    quote = '"' if "'" in head + tail and '"' not in head + tail else "'"
    budget = (limit - 3) // 2
    front, used = [], 0
    for char in head:
        piece = _escape_char(char, quote)
        if used + len(piece) > budget:
            break
        front.append(piece)
        used += len(piece)
    back, used = [], 0
    for char in reversed(tail):
        piece = _escape_char(char, quote)
        if used + len(piece) > budget:
            break
        back.append(piece)
        used += len(piece)
    return f"{quote}{''.join(front)}…{''.join(reversed(back))}{quote}", True


def _escape_char(char: str, quote: str) -> str:
    if char == quote or char == "\\":
        return "\\" + char
    if char.isprintable():
        return char
    return repr(char)[1:-1]


def _printable(text: str) -> str:
    """``text`` with every unprintable character escaped (a safety net for foreign reprs)."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def clip(text: str, limit: int = MESSAGE_LIMIT) -> str:
    """``text`` escaped and, beyond ``limit`` characters, elided in the middle (no quotes added)."""
    if len(text) > 4 * limit:  # escaping only lengthens, so cut first to bound the work
        text = f"{_printable(text[: 2 * limit])}…{_printable(text[-2 * limit:])}"
    else:
        text = _printable(text)
    if len(text) <= limit:
        return text
    keep = (limit - 1) // 2
    return f"{text[:keep]}…{text[len(text) - (limit - 1 - keep):]}"


def _scalar_repr(value: Any, limit: int) -> str:
    if isinstance(value, str):
        return _quoted(value, limit)[0]
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 3000:
        # repr of a huge int is slow (and refused beyond 4300 digits)
        return f"<int of about {int(value.bit_length() * 0.30103) + 1} digits>"
    if isinstance(value, (bytes, bytearray)):
        return clip(repr(bytes(value[: limit + 1])), limit)
    try:
        text = repr(value)
    except Exception:  # a broken __repr__ must not hide the error being reported
        text = f"<{type(value).__name__}>"
    return clip(text, limit)


def _bounded_repr(value: Any, limit: int) -> tuple[str, bool]:
    """Render nested lists, tuples, sets and dicts, without recursion, until ``limit`` chars.

    Returns the text and whether it is complete.  An incomplete text ends
    after the last whole item that fits, then '…' and the open brackets.
    """
    out: list[str] = []
    used = 0
    inner = max(limit // 2, 8)
    stack: list[list] = []        # [item iterator, is_mapping, closing bracket, first item?]
    cut = None                    # (length, closing brackets) after the last item that fitted
    todo: list[Any] = [value]     # the next value to render (a mapping's value follows its key)
    while True:
        if todo:
            item = todo.pop()
            if isinstance(item, (list, tuple, set, frozenset, dict)) and not hasattr(item, "_fields"):
                if isinstance(item, dict):
                    opening, closing, is_map, items = "{", "}", True, iter(item.items())
                elif isinstance(item, list):
                    opening, closing, is_map, items = "[", "]", False, iter(item)
                elif isinstance(item, tuple):
                    opening, closing, is_map, items = "(", ",)" if len(item) == 1 else ")", False, iter(item)
                elif item:
                    opening, closing, is_map, items = "{", "}", False, iter(item)
                else:
                    opening, closing, is_map, items = f"{type(item).__name__}(", ")", False, iter(())
                out.append(opening)
                used += len(opening)
                stack.append([items, is_map, closing, True])
            else:
                token = _scalar_repr(item, inner)
                out.append(token)
                used += len(token)
        if used > limit:
            text = "".join(out)
            if cut is None:
                return text[:limit] + "…", False
            return f"{text[:cut[0]]}, …{cut[1]}", False
        if not stack:
            return "".join(out), True
        if todo:  # a mapping's value is waiting: it follows its key
            continue
        frame = stack[-1]
        items, is_map, closing, first = frame
        nxt = next(items, _NOTHING)
        if nxt is _NOTHING:
            out.append(closing)
            used += len(out[-1])
            stack.pop()
            continue
        if not first:
            cut = (used, "".join(f[2] for f in reversed(stack)))
            out.append(", ")
            used += 2
        frame[3] = False
        if is_map:
            key, val = nxt
            token = _scalar_repr(key, inner) + ": "
            out.append(token)
            used += len(token)
            todo.append(val)
        else:
            todo.append(nxt)


# ---------------------------------------------------------------------------


def names_list(names, limit: int = 8) -> str:
    """At most ``limit`` names, so a 100-joint description stays a one-line message.

    Examples
    --------
    >>> names_list(["a", "b", "c"], limit=2)
    'a, b, ... (1 more)'
    """
    names = list(names)
    shown = ", ".join(map(str, names[:limit])) or "(none)"
    return shown + (f", ... ({len(names) - limit} more)" if len(names) > limit else "")
