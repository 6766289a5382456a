"""The hardened YAML loader: safe semantics, bounded refusals, one-line messages."""

from __future__ import annotations

import datetime
import doctest
import math
import resource
import subprocess
import sys
import tracemalloc
from types import SimpleNamespace

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from minjerk_cli import messages
from minjerk_cli.errors import InputError
from minjerk_cli.io import yaml as safe_yaml
from minjerk_cli.io.yaml import MAX_DEPTH, load
from minjerk_cli.messages import brief

HAVE_LIBYAML = bool(getattr(yaml, "__with_libyaml__", False))

BILLION_LAUGHS = """\
a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]
c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]
d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]
e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]
f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]
g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]
h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]
i: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]
"""


def refusal(text: str, source: str = "f.yaml", **kwargs) -> str:
    """The message of the InputError that load() raises, checked to be one bounded, printable line."""
    with pytest.raises(InputError) as info:
        load(text, source, **kwargs)
    message = str(info.value)
    assert "\n" not in message and len(message) <= 300 and message.isprintable(), message
    return message


@pytest.fixture(params=["libyaml", "pure-python"])
def parser(request, monkeypatch):
    """Run a test with libyaml's parser and again with PyYAML's pure-Python fallback."""
    if request.param == "libyaml":
        if not HAVE_LIBYAML:
            pytest.skip("PyYAML built without libyaml")
        return request.param
    machinery = safe_yaml._yaml()
    fallback = SimpleNamespace(**vars(machinery))
    fallback.parser_class, fallback.byte_offsets = safe_yaml._pure_python_parser(), False
    monkeypatch.setattr(safe_yaml, "_yaml", lambda: fallback)
    return request.param


def knot_file(rows: int) -> str:
    body = "\n".join(f"  - [{i}.5, {2 * i}, -{i}.25, 1.0e-3, {i}, 7]" for i in range(rows))
    times = ", ".join(f"{0.1 * i:.1f}" for i in range(rows))
    return f"joints: [j1, j2, j3, j4, j5, j6]\nsample_period: 0.01\ntimes: [{times}]\nknots:\n{body}\n"


# ---------------------------------------------------------------------------
# plain documents


def test_plain_document(parser):
    text = ("name: arm\nunits: deg\njoints: [j1, j2]\nsample_period: 0.01\n"
            "knots:\n  - [0, 1.5]\n  - [-3, .inf]\nx: ~\nok: yes\n")
    assert load(text, "k.yaml") == {"name": "arm", "units": "deg", "joints": ["j1", "j2"], "sample_period": 0.01,
                                    "knots": [[0, 1.5], [-3, math.inf]], "x": None, "ok": True}


@pytest.mark.parametrize("text", ["", "# only a comment\n", "---\n...\n"])
def test_empty_document_is_none(text):
    assert load(text, "f.yaml") is None


def test_yaml_1_1_scalars_as_safe_loader():
    text = "[0x1f, 0o17, 017, 0b101, 1_000, 1:30, +12, -0, 1.5e+3, 1:30.5, .NaN, -.inf, on, Off, NULL, '12', 2e3]"
    ours = load(text, "f.yaml")
    assert _same(ours, yaml.safe_load(text)) and math.isnan(ours[10])
    assert ours[-2:] == ["12", "2e3"]  # YAML 1.1: a float needs a dot


def test_dates_are_read_as_text():
    # The callers want numbers and strings: a date stays the text the user wrote.
    assert load("d: 2020-01-01\nt: 2001-12-14t21:59:43.10-05:00", "f.yaml") == {
        "d": "2020-01-01", "t": "2001-12-14t21:59:43.10-05:00"}
    assert load("!!timestamp 2020-01-01", "f.yaml") == "2020-01-01"
    assert load("d: 2020-13-45", "f.yaml") == {"d": "2020-13-45"}  # text, so not checked as a date
    assert isinstance(yaml.safe_load("2020-01-01"), datetime.date)  # what SafeLoader would have given


def test_empty_documents_after_the_first_are_ignored():
    # the way `ros2 topic echo --once` prints a message: a trailing "---"
    assert load("a: 1\n---\n", "f.yaml") == {"a": 1}
    assert load("--- # header\na: 1\n...\n---\n...\n---   # end\n", "f.yaml") == {"a": 1}
    for second in ("---\nb: 2\n", "--- ''\n", "--- ~\n", "--- &x\n", "--- !!str\n", "---\n- 1\n"):
        message = refusal("a: 1\n" + second)
        assert message.endswith("line 2, column 1: expected a single document, but found another "
                                "(the first began on line 1)"), second


def test_bare_merge_and_value_indicators_are_strings():
    assert load("a: <<\nb: =\nc: [<<, =]\n=: 1", "f.yaml") == {"a": "<<", "b": "=", "c": ["<<", "="], "=": 1}


def test_non_str_text_is_a_type_error():
    with pytest.raises(TypeError, match="str"):
        load(b"a: 1", "f.yaml")


# ---------------------------------------------------------------------------
# aliases: legitimate use, bombs


def test_aliases_used_legitimately(parser):
    text = """\
home: &home [0, 0, 0]
limits: &lim {v: 2.0, a: 9.0}
knots: [*home, [10, 5, 1], *home]
j1: {<<: *lim, a: 4.0}
name: &n arm
again: *n
"""
    doc = load(text, "k.yaml")
    assert doc["knots"] == [[0, 0, 0], [10, 5, 1], [0, 0, 0]]
    assert doc["j1"] == {"v": 2.0, "a": 4.0}
    assert doc["again"] == "arm"
    assert doc["knots"][0] is doc["home"]  # shared, as with SafeLoader: nothing is copied


def test_merge_precedence_is_safe_loaders():
    text = "a: &a {x: 1, y: 1}\nb: &b {y: 2, z: 2}\nc:\n  <<: [*a, *b]\n  z: 3\n"
    assert load(text, "f.yaml") == yaml.safe_load(text)
    assert load(text, "f.yaml")["c"] == {"x": 1, "y": 1, "z": 3}


def test_large_list_aliased_is_fine_when_the_total_is_small():
    values = ", ".join(str(i) for i in range(100_000))
    doc = load(f"a: &big [{values}]\nb: [*big, *big]\n", "f.yaml")
    assert len(doc["b"]) == 2 and doc["b"][1][-1] == 99_999


def test_billion_laughs_refused_fast_and_small(parser):
    assert len(BILLION_LAUGHS) == 342
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    tracemalloc.start()
    try:
        with pytest.raises(InputError, match=r"^f\.yaml: invalid YAML: line \d+, column \d+: document too large: "
                                             r"more than 1000000 nodes once aliases are expanded$"):
            load(BILLION_LAUGHS, "f.yaml")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    rss_growth_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss_before
    assert peak < 50e6           # Python allocations
    assert rss_growth_kb < 300e3  # everything, libyaml's included (ru_maxrss is in kB on Linux)


def test_expanded_size_counts_nested_aliases(monkeypatch):
    text = "a: &a [1, 2, 3, 4]\nb: &b [*a, *a]\nc: [*b, *b]\n"  # 5 + 11 + 23 + 1 + 3 keys = 43 nodes expanded
    assert load(text, "f.yaml")["c"] == [[[1, 2, 3, 4]] * 2] * 2
    monkeypatch.setattr(safe_yaml, "MAX_NODES", 42)
    assert "line 3, column 9: document too large: more than 42 nodes" in refusal(text)
    monkeypatch.setattr(safe_yaml, "MAX_NODES", 43)
    assert load(text, "f.yaml")["b"] == [[1, 2, 3, 4]] * 2


def test_too_many_aliases(monkeypatch):
    monkeypatch.setattr(safe_yaml, "MAX_ALIASES", 5)
    assert load("a: &a 1\nb: [*a, *a, *a, *a, *a]", "f.yaml")["b"] == [1] * 5
    assert "line 2, column 25: more than 5 aliases" in refusal("a: &a 1\nb: [*a, *a, *a, *a, *a, *a]")


def test_many_aliases_of_a_scalar_refused_by_default():
    text = "a: &a 1\nb: [" + ", ".join(["*a"] * (safe_yaml.MAX_ALIASES + 1)) + "]"
    assert f"more than {safe_yaml.MAX_ALIASES} aliases" in refusal(text)


@pytest.mark.parametrize(("text", "problem"), [
    ("&a [1, *a]", r"line 1, column 8: \[1\]: alias \*a is inside its own anchor \(a recursive structure\)"),
    ("a: &a {b: *a}", r"line 1, column 11: a\.b: alias \*a is inside its own anchor"),
    ("a: *nope", r"line 1, column 4: a: found undefined alias \*nope"),
    ("a: &x 1\nb: &x 2", r"line 2, column 4: b: anchor &x is defined twice"),
])
def test_bad_aliases(parser, text, problem):
    with pytest.raises(InputError, match=problem):
        load(text, "f.yaml")


# ---------------------------------------------------------------------------
# nesting depth


DEEP = {
    "flow list": "[" * 3000 + "]" * 3000,
    "flow mapping": "{a: " * 3000 + "1" + "}" * 3000,
    "block list": "- " * 3000 + "x\n",
    "block mapping": "".join("  " * i + "a:\n" for i in range(3000)),
    "mixed block": "".join("  " * i + ("- a:\n" if i % 2 == 0 else "  b:\n") for i in range(3000)),
}


#: How a newer libyaml refuses deep flow nesting on its own (still one line, still an InputError).
LIBYAML_DEPTH = "exceeded maximum nesting depth"


@pytest.mark.parametrize("style", list(DEEP))
def test_deep_nesting_is_one_line(parser, style):
    message = refusal(DEEP[style], "deep.yaml")
    assert message.startswith("deep.yaml: invalid YAML: line ")
    # newer libyaml (PyYAML >= 6.0.4) stops flow nesting itself at 1000 levels, before our limit of 64
    assert message.endswith(f": nested deeper than {MAX_DEPTH} levels") or LIBYAML_DEPTH in message


def test_very_deep_flow_nesting_stops_early():
    # libyaml's own composer would overflow the C stack here; reading stops at level 65
    message = refusal("[" * 200_000 + "]" * 200_000)
    assert message.endswith("line 1, column 65: nested deeper than 64 levels") or LIBYAML_DEPTH in message


def test_depth_limit_is_exact():
    assert load("[" * MAX_DEPTH + "]" * MAX_DEPTH, "f.yaml") is not None
    refusal("[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1))


def test_depth_counts_expanded_aliases(monkeypatch):
    monkeypatch.setattr(safe_yaml, "MAX_DEPTH", 6)
    assert load("a: &a [[[1]]]\nb: [[*a]]", "f.yaml")["b"] == [[[[[1]]]]]  # 1 + 2 + 3 levels
    assert "line 2, column 7: nested deeper than 6 levels once alias *a is expanded" in refusal(
        "a: &a [[[1]]]\nb: [[[*a]]]")
    # ... and through an anchor that itself holds an alias
    assert "once alias *b is expanded" in refusal("a: &a [[[1]]]\nb: &b [*a]\nc: [[*b]]")


# ---------------------------------------------------------------------------
# duplicate and unhashable keys


@pytest.mark.parametrize(("text", "problem"), [
    ("a: 1\nb: 2\na: 3\n", r"line 3, column 1: duplicate key 'a' \(first on line 1\)$"),
    ("network:\n  step: 1\n  rk4: yes\n  step: 2\n",
     r"line 4, column 3: network: duplicate key 'step' \(first on line 2\)$"),
    ("knots:\n  - {x: 1}\n  - {x: 1, x: 2}\n",
     r"line 3, column 12: knots\[1\]: duplicate key 'x' \(first on line 3, column 6\)$"),
    ("{1: a, true: b}", r"line 1, column 8: duplicate key True \(first on line 1, column 2\)$"),
    ("<<: {a: 1}\n<<: {b: 2}\n", r"line 2, column 1: duplicate key '<<' \(first on line 1\)$"),
])
def test_duplicate_keys(parser, text, problem):
    with pytest.raises(InputError, match=r"^f\.yaml: invalid YAML: " + problem):
        load(text, "f.yaml")


@pytest.mark.parametrize(("text", "shown"), [
    ("? [a, b]\n: 1\n", "a list ['a', 'b']"),
    ("? {a: 1}\n: 1\n", "a mapping {'a': 1}"),
    ("{[a]: 1}", "a list ['a']"),
])
def test_unhashable_keys(parser, text, shown):
    assert refusal(text).endswith(f"a mapping key must be a scalar, not {shown}")


# ---------------------------------------------------------------------------
# tags


BAD_TAGS = [
    ("!!timestamp 45", r"cannot read '45' as !!timestamp: not a date or date-time"),
    ("!!timestamp 2020-13-01", r"cannot read '2020-13-01' as !!timestamp: month must be in 1\.\.12"),
    ("!!int abc", r"cannot read 'abc' as !!int"),
    ("!!int ''", r"cannot read '' as !!int"),
    ("!!int 1.5", r"cannot read '1\.5' as !!int"),
    ("!!float ''", r"cannot read '' as !!float"),
    ("!!float fast", r"cannot read 'fast' as !!float"),
    ("!!bool maybe", r"cannot read 'maybe' as !!bool"),
    ("!!null x", r"cannot read 'x' as !!null"),
    ("!!binary '@@@'", r"tag !!binary is not accepted: it makes bytes"),
    ("!!binary aGVsbG8=", r"tag !!binary is not accepted: it makes bytes"),
    ("!!set {a, b}", r"tag !!set is not accepted: it makes a set"),
    ("!!omap [{a: 1}]", r"tag !!omap is not accepted"),
    ("!!pairs [{a: 1}]", r"tag !!pairs is not accepted"),
    ("!!python/object:os.system x", r"unsupported tag !!python/object:os\.system: only plain data"),
    ("!!python/object/apply:os.system [ls]", r"unsupported tag !!python/object/apply:os\.system"),
    ("!!python/name:os.system ''", r"unsupported tag !!python/name:os\.system"),
    ("!foo x", r"unsupported tag !foo"),
    ("!foo [1]", r"unsupported tag !foo"),
    ("!foo {a: 1}", r"unsupported tag !foo"),
    ("!<tag:example.com,2000:app/x> 1", r"unsupported tag tag:example\.com,2000:app/x"),
    ("!!str [a]", r"tag !!str cannot be used on a list"),
    ("!!seq a", r"tag !!seq cannot be used on a scalar"),
    ("!!map [1]", r"tag !!map cannot be used on a list"),
    ("!!int " + "9" * 5000, r"number '9+…9+' \(5000 chars\) is too long"),
]


@pytest.mark.parametrize(("value", "problem"), BAD_TAGS, ids=[t[0][:30] for t in BAD_TAGS])
def test_bad_tags(parser, value, problem):
    with pytest.raises(InputError, match=r"^f\.yaml: invalid YAML: line 2, column 7: knot: " + problem):
        load("a: 1\nknot: " + value + "\n", "f.yaml")


def test_good_explicit_tags():
    text = "[!!int '12', !!float 1, !!str 12, !!bool yes, !!null '', !!seq [1], !!map {a: 1}, ! 12, !!int 1:30]"
    assert load(text, "f.yaml") == [12, 1.0, "12", True, None, [1], {"a": 1}, 12, 90]


def test_sexagesimal_numbers_are_bounded():
    # base-60 integers cost quadratic time in their length; they stay short
    assert "is too long" in refusal("1" + ":59" * 50_000)


# ---------------------------------------------------------------------------
# syntax errors, characters, documents


@pytest.mark.parametrize(("text", "problem"), [
    ("x: [1, 2", r"line 2, column 1: did not find expected ',' or '\]'|line 1, column 9: expected ',' or '\]'"),
    ("a: 1\n---\nb: 2\n",
     r"line 2, column 1: expected a single document, but found another \(the first began on line 1\)"),
    ("a:\n\t- b", r"line 2, column 1: found character .*that cannot start any token"),
    ("a: b: c", r"line 1, column 5: mapping values are not allowed"),
])
def test_syntax_errors(parser, text, problem):
    with pytest.raises(InputError, match=r"^f\.yaml: invalid YAML: (" + problem + ")"):
        load(text, "f.yaml")


@pytest.mark.parametrize(("text", "where", "char"), [
    ("name: \x1b[31mred", "line 1, column 7", "'\\x1b'"),
    ("é: ok\nab\x00c", "line 2, column 3", "'\\x00'"),
    ("a: \udc80", "line 1, column 4", "'\\udc80'"),
])
def test_unacceptable_characters_located_and_escaped(parser, text, where, char):
    message = refusal(text)
    assert f"invalid YAML: {where}: unacceptable character {char}" in message
    assert "\x1b" not in message and "\x00" not in message


def test_what_names_the_input():
    assert refusal("step: !!float fast", "--set", what="value").startswith(
        "--set: invalid value: line 1, column 7: step: cannot read 'fast' as !!float")


# ---------------------------------------------------------------------------
# bounded messages


def test_long_values_are_elided_in_messages():
    message = refusal("a: !!int " + "x" * 100_000)
    assert "(100000 chars)" in message and "…" in message


def test_long_duplicate_key_is_elided():
    key = "k" * 10_000
    assert "(10000 chars) (first on line 1)" in refusal(f"? {key}\n: 1\n? {key}\n: 2\n")


def test_long_and_odd_sources_are_elided_and_escaped():
    message = refusal("a: [", "dir/" + "x" * 1000 + "\n\x1b.yaml")
    assert message.startswith("dir/x") and "…" in message and "\\n\\x1b.yaml: invalid YAML" in message
    assert message.index(": invalid YAML") <= 100  # the source is cut, not the problem


def test_long_key_path_is_elided():
    text = "".join("  " * i + "k" * 50 + f"{i}:\n" for i in range(10)) + "  " * 10 + "x: !!int no\n"
    message = refusal(text)
    assert "…" in message and message.endswith("k9.x: cannot read 'no' as !!int")


# ---------------------------------------------------------------------------
# brief


def test_brief_elides_long_strings_in_the_middle():
    assert brief("a" * 12345, limit=12) == "'aaaa…aaaa' (12345 chars)"
    assert brief("short") == "'short'"
    text = brief("head" + "x" * 10**7 + "tail")
    assert text.startswith("'headxx") and text.endswith("xxtail' (10000008 chars)") and len(text) < 90


def test_brief_escapes_control_characters():
    shown = brief("\x1b[2J\x1b[31mred\nline\u202eevil\x00" * 100)
    assert shown.isprintable() and "\x1b" not in shown and "\\x1b" in shown
    assert brief("a\nb\x1b") == repr("a\nb\x1b")


def test_brief_is_bounded_for_huge_and_deep_containers():
    big = list(range(10**6))
    deep: list = []
    inner = deep
    for _ in range(100_000):  # far beyond the recursion limit
        inner.append([])
        inner = inner[0]
    assert brief(big, limit=20) == "[0, 1, 2, 3, 4, 5, 6, …] (1000000 items)"
    assert len(brief(deep)) < 100
    assert brief({"k": big}).endswith("…]} (1 item)")
    assert brief([["x" * 10**6]] * 10**6).endswith("(1000000 items)")


def test_brief_other_values():
    assert brief({"joints": ["j1", "j2"], "h": 0.01}) == "{'joints': ['j1', 'j2'], 'h': 0.01}"
    assert brief((1,)) == "(1,)" and brief(set()) == "set()" and brief(None) == "None"
    assert brief(10**10000) == "<int of about 10001 digits>"
    assert brief(b"\x00" * 1000).endswith("(1000 bytes)")
    assert brief("it's") == '"it\'s"'
    assert len(brief("it's \" " * 100)) < 90


@given(st.text(max_size=200), st.integers(min_value=8, max_value=80))
@settings(max_examples=300, deadline=None)
def test_brief_property(text, limit):
    shown = brief(text, limit)
    assert shown.isprintable()
    if len(repr(text)) <= limit:
        assert shown == repr(text)
    else:
        assert len(shown) <= limit + len(f" ({len(text)} chars)")
        assert shown.endswith(f" ({len(text)} chars)")


# ---------------------------------------------------------------------------
# fallback, import, speed


def test_pure_python_fallback_gives_the_same_data(parser):
    text = knot_file(300) + "base: &b {v: 1}\nj: {<<: *b, a: 2}\n"
    assert load(text, "k.yaml") == yaml.load(text, Loader=yaml.SafeLoader)


@pytest.mark.skipif(not HAVE_LIBYAML, reason="PyYAML built without libyaml")
def test_a_long_knot_file_reads_as_csafeloader_reads_it():
    # its speed against CSafeLoader is measured in bench/bench_refusals.py
    text = knot_file(5_000)
    assert load(text, "k.yaml") == yaml.load(text, Loader=yaml.CSafeLoader)


def test_import_is_light():
    code = ("import sys, minjerk_cli.io.yaml as s; "
            "print(sorted(m for m in ('typer', 'rich', 'yaml', 'numpy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_public_api_and_docstring_examples():
    assert safe_yaml.__all__ == ["MAX_ALIASES", "MAX_DEPTH", "MAX_NODES", "load"]
    assert (safe_yaml.MAX_DEPTH, safe_yaml.MAX_ALIASES, safe_yaml.MAX_NODES) == (64, 10_000, 1_000_000)
    attempted = 0
    for module in (safe_yaml, messages):
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
        assert result.failed == 0
        attempted += result.attempted
    assert attempted >= 8


# ---------------------------------------------------------------------------
# properties


PROPERTY = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
TOKENS = ["a", "b", ": ", "- ", "\n", "  ", "&x ", "&y ", "*x", "*y", "<<", "[", "]", "{", "}", ", ", "? ",
          "!!int ", "!!str ", "!!float ", "!!bool ", "!!seq ", "!!map ", "!!timestamp ", "!foo ", "! ", "1", "0x1f",
          "1:30", ".nan", "-.inf", "1e3", "1.5", "yes", "~", "null", "'q'", '"d"', "=", "2001-01-01", "---", "...",
          "#c", "|\n", ">\n", "_", "\x1b", "\t"]
yaml_like = st.lists(st.sampled_from(TOKENS), max_size=30).map("".join)


@given(st.text(max_size=300) | yaml_like)
@PROPERTY
def test_any_text_gives_data_or_one_line_input_error(text):
    try:
        load(text, "f.yaml")
    except InputError as exc:
        message = str(exc)
        assert message.startswith("f.yaml: invalid YAML: ")
        assert "\n" not in message and len(message) <= 300 and message.isprintable()


@given(st.binary(max_size=300), st.sampled_from([("utf-8", "surrogateescape"), ("latin-1", "strict"),
                                                  ("utf-16", "replace")]))
@PROPERTY
def test_any_decoded_bytes_give_data_or_one_line_input_error(data, codec):
    try:
        load(data.decode(*codec), "f.yaml")
    except InputError as exc:
        message = str(exc)
        assert "\n" not in message and len(message) <= 300 and message.isprintable()


def _plain(value) -> bool:
    if isinstance(value, list):
        return all(_plain(v) for v in value)
    if isinstance(value, dict):
        return all(_plain(k) and _plain(v) for k, v in value.items())
    return value is None or isinstance(value, (bool, int, float, str))


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if type(a) is not type(b):
        return False
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        # keys pairwise too: a NaN key (``? .nan``) equals no other loader's NaN object under ==
        return (len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
                and all(_same(a[x], b[y]) for x, y in zip(a, b, strict=True)))
    return a == b


@given(yaml_like)
@PROPERTY
def test_same_data_as_safe_loader_whenever_both_read_it(text):
    try:
        ours = load(text, "f.yaml")
    except InputError:
        return
    try:
        # the same parser as load(): the two parsers differ on a few corner cases, e.g. a bare "! "
        theirs = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError:
        return  # the documented leniencies: a bare '<<' or '=', an implicit date that is no date
    if _plain(theirs):
        assert _same(ours, theirs)


plain_data = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(),
    lambda children: st.lists(children, max_size=5)
    | st.dictionaries(st.text(max_size=10) | st.integers(), children, max_size=5),
    max_leaves=30,
)


@pytest.mark.slow
@given(plain_data, st.booleans())
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_plain_data_round_trips_through_safe_dump(data, flow):
    text = yaml.safe_dump(data, default_flow_style=flow, allow_unicode=flow, sort_keys=False)
    reference = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    # The emitter writes some characters raw that YAML 1.1 then reads as line breaks (U+0085 in
    # a quoted key); there the data cannot round-trip, and load() must read what SafeLoader reads.
    assert _same(load(text, "f.yaml"), data if _same(reference, data) else reference)
