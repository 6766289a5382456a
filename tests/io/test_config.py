"""Configuration: the generated default file, merging, ``--set`` typing and the paper's config."""

from __future__ import annotations

import re

import pytest
import yaml
from conftest import ROOT

from minjerk_cli.cli.common import exit_status
from minjerk_cli.errors import InputError
from minjerk_cli.io import config as config_module
from minjerk_cli.io.config import SCHEMA, apply_set, default_yaml, defaults, load_config, merge

DEFAULT_FILE = ROOT / "configs" / "default.yaml"
SIMON_FILE = ROOT / "configs" / "simon1993.yaml"


# ---------------------------------------------------------------------------
# configs/default.yaml


def test_default_file_is_the_generated_text():
    assert DEFAULT_FILE.read_text(encoding="utf-8") == default_yaml(), (
        "configs/default.yaml is stale: regenerate it from minjerk_cli.config.default_yaml()"
    )


def test_every_schema_key_is_in_the_default_file():
    text = DEFAULT_FILE.read_text(encoding="utf-8")
    doc = yaml.safe_load(text)
    assert set(doc) == set(SCHEMA)
    for section, keys in SCHEMA.items():
        assert re.search(rf"^{section}:$", text, re.M), section
        assert set(doc[section]) == set(keys), section
        for key in keys:
            assert re.search(rf"^  {key}: ", text, re.M), f"{section}.{key}"


def test_default_file_values_are_the_defaults_with_their_types():
    doc = yaml.safe_load(DEFAULT_FILE.read_text(encoding="utf-8"))
    want = defaults()
    assert doc == want
    for section, keys in want.items():
        for key, value in keys.items():
            assert type(doc[section][key]) is type(value), f"{section}.{key}: {doc[section][key]!r}"


def test_every_key_has_a_comment():
    lines = default_yaml().splitlines()
    for section, keys in SCHEMA.items():
        for key in keys:
            i = lines.index(f"  {key}: {config_module._yaml_scalar(SCHEMA[section][key].default)}")
            assert lines[i - 1].startswith("  # "), f"{section}.{key} has no comment"


def test_default_file_loads_as_a_config():
    assert load_config(DEFAULT_FILE) == defaults()


@pytest.mark.parametrize("value", [1e-9, 1.25e-9, 1.2345678901234567e-7, 2e10, 3.3e7, 1e-4, 6.02214076e23, -2.5e-8])
def test_yaml_scalar_round_trips(value):
    """Floats outside [1e-3, 1e6) are written in exponent form that YAML 1.1 reads back exactly."""
    text = config_module._yaml_scalar(value)
    back = yaml.safe_load(text)
    assert isinstance(back, float), text
    assert back == value, text


def test_defaults_are_fresh_copies():
    a = defaults()
    a["network"]["step"] = 123.0
    assert defaults()["network"]["step"] == 0.005


# ---------------------------------------------------------------------------
# --config merges over the defaults


def test_partial_config_file_merges_over_defaults(write_file):
    path = write_file("partial.yaml", "network:\n  step: 0.001\n  init: zeros\nannealing:\n  enabled: false\n")
    cfg = load_config(path)
    want = defaults()
    want["network"]["step"] = 0.001
    want["network"]["init"] = "zeros"
    want["annealing"]["enabled"] = False
    assert cfg == want


def test_empty_config_file_and_empty_section(write_file):
    assert load_config(write_file("empty.yaml", "")) == defaults()
    assert load_config(write_file("section.yaml", "network:\n")) == defaults()


def test_set_applies_after_the_file_in_order(write_file):
    path = write_file("partial.yaml", "annealing:\n  restarts: 3\n")
    cfg = load_config(path, ["annealing.restarts=5", "annealing.restarts=7", "network.step=0.01"])
    assert cfg["annealing"]["restarts"] == 7
    assert cfg["network"]["step"] == 0.01


def test_merge_does_not_change_its_input():
    base = defaults()
    out = merge(base, {"network": {"step": 0.5}}, "test")
    assert out["network"]["step"] == 0.5
    assert base == defaults()


def test_config_file_types_like_the_defaults(write_file):
    path = write_file("typed.yaml", "network:\n  step: 1\n  check_every: 8.0\n  constraint_weight: [1, 2]\n")
    cfg = load_config(path)
    assert cfg["network"]["step"] == 1.0 and type(cfg["network"]["step"]) is float
    assert cfg["network"]["check_every"] == 8 and type(cfg["network"]["check_every"]) is int
    assert cfg["network"]["constraint_weight"] == [1.0, 2.0]
    assert all(type(w) is float for w in cfg["network"]["constraint_weight"])


# ---------------------------------------------------------------------------
# --set is typed by the default's type


@pytest.mark.parametrize("assignment, value, kind", [
    ("network.check_every=7", 7, int),
    ("network.check_every=7.0", 7, int),
    ("annealing.restarts=0", 0, int),
    ("annealing.seed=42", 42, int),
    ("network.step=0.001", 0.001, float),
    ("network.step=1", 1.0, float),
    ("network.step=1e-3", 1e-3, float),  # YAML 1.1 reads 1e-3 as text; the float default types it
    ("network.max_time=2.5e4", 2.5e4, float),
    ("network.lambda_initial=-0.5", -0.5, float),
    ("annealing.enabled=false", False, bool),
    ("annealing.enabled=true", True, bool),
    ("annealing.enabled=no", False, bool),
    ("annealing.enabled=On", True, bool),
    ("network.integrator=stiff", "stiff", str),
    ("network.init=zeros", "zeros", str),
    ("network.stiff_method=Radau", "Radau", str),
    ("exact.method=banded", "banded", str),
    ("network.constraint_weight=0.5", 0.5, float),
    ("network.constraint_weight=2", 2.0, float),
    ("network.constraint_weight=[1, 2.5, 3]", [1.0, 2.5, 3.0], list),
    ("network.constraint_weight = [0.2,0.4]", [0.2, 0.4], list),
])
def test_set_types_by_default(assignment, value, kind):
    section, key = assignment.split("=")[0].strip().split(".")
    cfg = apply_set(defaults(), assignment)
    got = cfg[section][key]
    assert type(got) is kind, f"{assignment} -> {got!r}"
    assert got == value
    if kind is list:
        assert all(type(w) is float for w in got)
    # nothing else changes
    rest = defaults()
    rest[section][key] = got
    assert cfg == rest


BAD_SETS = [
    ("network.step=abc", r"^sets: network\.step: expected a number, got 'abc'$"),
    ("network.step=", r"network\.step: expected a number, got ''$"),
    ("network.step=true", r"network\.step: expected a number, got True$"),
    ("network.step=.nan", r"network\.step: expected a finite number, got nan$"),
    ("network.step=1" + "0" * 400, r"network\.step: expected a finite number, got 10+…0+$"),  # elided: one short line
    ("network.step=0", r"network\.step: must be positive, got 0$"),
    ("network.step=-1", r"network\.step: must be positive, got -1$"),
    ("network.step=[1, 2]", r"network\.step: expected a number, got \[1, 2\]$"),
    ("network.check_every=2.5", r"network\.check_every: expected a whole number, got 2\.5$"),
    ("network.check_every=0", r"network\.check_every: must be >= 1, got 0$"),
    ("annealing.restarts=-1", r"annealing\.restarts: must be >= 0, got -1$"),
    ("annealing.perturbation=-0.1", r"annealing\.perturbation: must be >= 0, got -0\.1$"),
    ("annealing.enabled=maybe", r"annealing\.enabled: expected true or false, got 'maybe'$"),
    ("annealing.enabled=1", r"annealing\.enabled: expected true or false, got 1$"),
    ("network.init=random", r"network\.init: unknown value 'random'; expected one of trig, quintic, linear, zeros$"),
    ("network.stiff_method=bdf", r"network\.stiff_method: unknown value 'bdf'; expected one of BDF, Radau$"),
    ("network.integrator=4", r"network\.integrator: expected one of rk4, stiff, got 4$"),
    ("network.constraint_weight=[]", r"network\.constraint_weight: an empty list; give one number or one per"),
    ("network.constraint_weight=[1, 0]", r"network\.constraint_weight: every weight must be positive, got \[1, 0\]$"),
    ("network.constraint_weight=-1", r"network\.constraint_weight: must be positive, got -1$"),
    ("network.constraint_weight=[1, x]", r"network\.constraint_weight: expected a number, got 'x'$"),
    ("network.stepp=1", r"^sets: network\.stepp: unknown key; keys of network: integrator, step, "),
    ("netwrk.step=1", r"^sets: netwrk: unknown section; known sections: exact, network, annealing, limits, torque_change, soft$"),
    ("network.step", r"^sets 'network\.step': expected section\.key=value"),
    ("step=1", r"^sets 'step=1': expected section\.key=value"),
    ("network.a.b=1", r"^sets 'network\.a\.b=1': expected section\.key=value"),
]


@pytest.mark.parametrize("assignment, pattern", BAD_SETS, ids=[a[:40] for a, _ in BAD_SETS])
def test_bad_set(assignment, pattern):
    with pytest.raises(InputError) as info:
        load_config(None, [assignment])
    message = str(info.value)
    assert "\n" not in message and len(message) <= 300
    assert re.search(pattern, message), message
    assert exit_status(type(info.value)) == 2


BAD_FILES = {
    "unknown-key": ("network:\n  stepp: 1\n", r"^{path}: network\.stepp: unknown key; keys of network: "),
    "unknown-section": ("networks:\n  step: 1\n",
                        r"^{path}: networks: unknown section; known sections: exact, network, annealing, limits, torque_change, soft$"),
    "section-not-mapping": ("network: [1, 2]\n", r"^{path}: network: expected a mapping of keys, got \[1, 2\]$"),
    "file-not-mapping": ("[network]\n", r"^{path}: expected a mapping of sections"),
    "int-not-whole": ("annealing:\n  restarts: 2.5\n", r"^{path}: annealing\.restarts: expected a whole number, got 2\.5$"),
    "float-inf": ("network:\n  tolerance: .inf\n", r"^{path}: network\.tolerance: expected a finite number, got inf$"),
    "huge-int": ("network:\n  step: 1" + "0" * 400 + "\n", r"^{path}: network\.step: expected a finite number"),
    "invalid-yaml": ("network: {\n", r"^{path}: invalid YAML: line \d+, column \d+: "),
    "control-character": ("network:\n  step: 0.1\x01\n", r"^{path}: invalid YAML: line \d+, column \d+: unacceptable character '\\x01'"),
}


@pytest.mark.parametrize("case", list(BAD_FILES), ids=list(BAD_FILES))
def test_bad_config_file(case, write_file):
    text, pattern = BAD_FILES[case]
    path = write_file("cfg.yaml", text)
    with pytest.raises(InputError) as info:
        load_config(path)
    message = str(info.value)
    assert "\n" not in message, message
    assert re.search(pattern.replace("{path}", re.escape(str(path))), message), message


def test_missing_config_file(tmp_path):
    with pytest.raises(InputError, match=r"nope\.yaml: config file not found$"):
        load_config(tmp_path / "nope.yaml")


# ---------------------------------------------------------------------------
# configs/simon1993.yaml: the paper's settings


def test_simon1993_config():
    cfg = load_config(SIMON_FILE)
    net, anneal = cfg["network"], cfg["annealing"]
    assert net["integrator"] == "rk4"
    assert net["step"] == 0.005
    assert net["constraint_weight"] == 1.0
    assert net["lambda_initial"] == 0.0
    assert net["init"] == "trig"
    assert anneal["enabled"] is True
    assert anneal["restarts"] == 10
    assert net["max_time"] == 1e6


def test_simon1993_holds_only_known_keys():
    doc = yaml.safe_load(SIMON_FILE.read_text(encoding="utf-8"))
    for section, keys in doc.items():
        assert section in SCHEMA
        assert set(keys) <= set(SCHEMA[section]), section
