"""The robot stack's formats: unit scales, URDF and MoveIt limits, merging, ROS JointTrajectory in.

Every reader is pure, so the tests feed it small files written on the spot
(plus the three PUMA 560 samples) and compare with values computed by hand.
"""

from __future__ import annotations

import ast
import doctest
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from minjerk_cli.errors import InputError
from minjerk_cli.io import limits as io_limits
from minjerk_cli.io import moveit, ros, units
from minjerk_cli.io import urdf as io_urdf
from minjerk_cli.io.limits import merge_limits
from minjerk_cli.io.moveit import read_joint_limits
from minjerk_cli.io.ros import is_joint_trajectory, read_joint_trajectory
from minjerk_cli.io.units import from_si, si_scale
from minjerk_cli.io.urdf import read_urdf
from minjerk_cli.model.limits import DescribedJoint, JointLimits

SAMPLES = Path(__file__).resolve().parents[2] / "sample_knots"
PUMA_URDF = SAMPLES / "puma560.urdf"
PUMA_MOVEIT = SAMPLES / "puma560_joint_limits.yaml"
PUMA_ROS = SAMPLES / "puma560_ros.yaml"
PUMA_JOINTS = ("j1", "j2", "j3", "j4", "j5", "j6")
PUMA_DEG = np.array([
    [10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [75, 30, 200, 60, -40, 80], [130, -45, 120, 110, -60, 70],
    [110, -55, 15, 20, 10, -10], [100, -70, -10, 60, 50, 10], [-10, -10, 100, -100, -40, 30], [-50, 10, 50, -30, 10, 20],
], dtype=float)
DEG = 180.0 / math.pi


@pytest.fixture
def write(tmp_path):
    """write(name, text) -> Path inside tmp_path."""

    def _write(name: str, text: str) -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return _write


def one_line(exc: pytest.ExceptionInfo) -> str:
    message = str(exc.value)
    assert "\n" not in message, f"message is not one line: {message!r}"
    return message


def urdf(*joints: str) -> str:
    return '<?xml version="1.0"?>\n<robot name="r">\n' + "\n".join(joints) + "\n</robot>\n"


def joint(name: str, kind: str = "revolute", limit: str = 'lower="-1" upper="1" velocity="0.5" effort="10"') -> str:
    inner = f"<limit {limit}/>" if limit is not None else ""
    return f'  <joint name="{name}" type="{kind}"><parent link="a"/><child link="b"/>{inner}</joint>'


# ---------------------------------------------------------------------------
# units


@pytest.mark.parametrize(("units", "factor"), [
    ("deg", math.pi / 180), ("degree", math.pi / 180), (" Degrees ", math.pi / 180),
    ("rad", 1.0), ("RADIAN", 1.0), ("radians", 1.0),
    ("m", 1.0), ("meter", 1.0), ("metres", 1.0), ("mm", 1e-3), ("MM", 1e-3),
])
def test_si_scale_of_known_units(units, factor):
    assert si_scale(units) == factor


@pytest.mark.parametrize("units", ["furlong", "", "   ", "counts"])
def test_si_scale_refuses_unknown_units_and_suggests_ros_scale(units):
    with pytest.raises(InputError, match=r"^knots\.yaml: units: .*has no known factor to SI \(deg, rad, m, mm.*\); "
                                         r"give ros_scale, the factor") as exc:
        si_scale(units, source="knots.yaml")
    assert repr(units) in one_line(exc)


def test_ros_scale_wins_over_any_units():
    assert si_scale("deg", ros_scale=0.5) == 0.5
    assert si_scale("encoder counts", ros_scale=2.5e-4) == 2.5e-4
    assert from_si("encoder counts", ros_scale=2.5e-4) == pytest.approx(4000.0, rel=1e-15)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "x"])
def test_ros_scale_must_be_positive_and_finite(bad):
    with pytest.raises(InputError, match=r"ros_scale: "):
        si_scale("counts", ros_scale=bad, source="k.yaml")


@pytest.mark.parametrize(("units", "factor"), [("deg", 180 / math.pi), ("Degrees", 180 / math.pi), ("mm", 1000.0),
                                               ("rad", 1.0), ("m", 1.0)])
def test_from_si(units, factor):
    assert from_si(units) == factor


def test_from_si_refuses_unknown_units():
    with pytest.raises(InputError, match=r"^k\.yaml: units: 'inch' has no known factor from SI"):
        from_si("inch", source="k.yaml")


@given(st.sampled_from(sorted(units._UNITS)), st.floats(-1e6, 1e6))
def test_from_si_inverts_si_scale(units, value):
    assert value * si_scale(units) * from_si(units) == pytest.approx(value, rel=1e-15, abs=1e-300)


# ---------------------------------------------------------------------------
# URDF


def test_sample_urdf_has_the_six_puma_joints():
    joints = read_urdf(PUMA_URDF)
    movable = [j for j in joints.values() if j.kind != "fixed"]
    assert tuple(j.name for j in movable) == PUMA_JOINTS
    assert all(j.kind == "revolute" for j in movable)
    assert [joints[n].velocity for n in ("j1", "j2", "j3")] == [0.35, 0.35, 0.35]
    assert all(joints[n].velocity >= 2.0 for n in ("j4", "j5", "j6"))
    assert all(j.acceleration is None and j.jerk is None for j in movable)  # URDF has none
    # wide enough for the plan, which swings j3 to about 231 deg
    assert joints["j3"].position[1] > math.radians(235)
    assert joints["tool_flange"] == DescribedJoint("tool_flange", "fixed")


def test_urdf_kinds_and_limits(write):
    path = write("r.urdf", urdf(
        joint("turn", "revolute", 'lower="-1.5" upper="2.5" velocity="0.35" effort="80"'),
        joint("wheel", "continuous", 'velocity="3" effort="5"'),
        joint("slide", "prismatic", 'lower="0" upper="0.25" velocity="0.1" effort="100"'),
        joint("free", "continuous", None),
        joint("weld", "fixed", None),
    ))
    joints = read_urdf(path)
    assert joints["turn"] == DescribedJoint("turn", "revolute", (-1.5, 2.5), 0.35, None, None)
    assert joints["wheel"] == DescribedJoint("wheel", "continuous", None, 3.0, None, None)
    assert joints["slide"] == DescribedJoint("slide", "prismatic", (0.0, 0.25), 0.1, None, None)
    assert joints["free"] == DescribedJoint("free", "continuous")
    assert joints["weld"].kind == "fixed"


def test_urdf_defaults_follow_the_spec(write):
    # a missing bound is 0 (URDF spec); velocity="0" is "not given", not "cannot move"
    path = write("r.urdf", urdf(joint("a", "revolute", 'upper="1" velocity="0" effort="1"')))
    assert read_urdf(path)["a"] == DescribedJoint("a", "revolute", (0.0, 1.0), None)


@pytest.mark.parametrize(("limit", "pattern"), [
    ('lower="-1" upper="1" velocity="fast" effort="1"', r"joint j1: limit\.velocity: expected a number, got 'fast'"),
    ('lower="-1" upper="1" velocity="-0.5" effort="1"', r"joint j1: limit\.velocity: must be >= 0, got -0\.5"),
    ('lower="2" upper="1" velocity="0.5" effort="1"', r"joint j1: limit\.lower: 2 is above limit\.upper 1"),
    ('lower="-1" upper="nan" velocity="0.5" effort="1"', r"joint j1: limit\.upper: expected a finite number"),
    ('lower="-1" upper="1" velocity="0.5" effort="-3"', r"joint j1: limit\.effort: must be >= 0"),
])
def test_urdf_bad_limits(write, limit, pattern):
    path = write("bad.urdf", urdf(joint("j1", "revolute", limit)))
    with pytest.raises(InputError, match=r"^.*bad\.urdf: " + pattern) as exc:
        read_urdf(path)
    one_line(exc)


@pytest.mark.parametrize(("text", "pattern"), [
    (urdf(joint("j1")).replace("</robot>", ""), r"invalid XML: .*line \d+, column \d+"),
    ("", r"invalid XML"),
    ('<sdf version="1.6"><model name="m"/></sdf>', r"expected a URDF with a <robot> root element, got <sdf>"),
    (urdf(joint("j1", "swivel")), r"joint j1: type: got 'swivel'; a URDF joint type is one of revolute"),
    (urdf('<joint type="revolute"/>'), r"joint #1: has no name attribute"),
    (urdf(joint("j1"), joint("j1")), r"joint j1: appears more than once"),
    ('<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:arg name="x"/></robot>',
     r"is a xacro file, not a URDF; expand it first"),
])
def test_urdf_malformed(write, text, pattern):
    path = write("bad.urdf", text)
    with pytest.raises(InputError, match=r"bad\.urdf: " + pattern) as exc:
        read_urdf(path)
    one_line(exc)


LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE robot [
  <!ENTITY lol "lol">
  <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
  <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
]>
<robot name="&lol3;"><joint name="j1" type="continuous"/></robot>
"""


@pytest.mark.parametrize("text", [LAUGHS, '<!doctype robot SYSTEM "file:///etc/passwd">\n<robot name="r"/>'])
def test_urdf_refuses_doctype_and_entities(write, text):
    path = write("bomb.urdf", text)
    with pytest.raises(InputError, match=r"bomb\.urdf: the URDF contains a DOCTYPE or ENTITY declaration") as exc:
        read_urdf(path)
    one_line(exc)


def test_urdf_missing_file(tmp_path):
    with pytest.raises(InputError, match=r"nope\.urdf: file not found"):
        read_urdf(tmp_path / "nope.urdf")


# ---------------------------------------------------------------------------
# MoveIt joint_limits.yaml


def test_sample_moveit_flags():
    joints = read_joint_limits(PUMA_MOVEIT)
    assert tuple(joints) == PUMA_JOINTS
    # has_velocity_limits: false -> the value beside it does not count
    assert joints["j1"].velocity is None
    assert joints["j1"].acceleration == 0.6 and joints["j1"].jerk == 1.0
    assert joints["j6"] == DescribedJoint("j6", "unknown", None, 1.0, None, None)


def test_moveit_values_count_only_with_their_flag(write):
    path = write("joint_limits.yaml", """
default_velocity_scaling_factor: 0.1
default_acceleration_scaling_factor: 0.1
joint_limits:
  a:
    has_position_limits: true
    min_position: -1.5
    max_position: 1.5
    has_velocity_limits: true
    max_velocity: 2
    has_acceleration_limits: false
    max_acceleration: 9.0
    has_jerk_limits: true
    max_jerk: 1e3
    has_effort_limits: true
    max_effort: 20
  b:
    max_velocity: 5.0
""")
    joints = read_joint_limits(path)
    assert joints["a"] == DescribedJoint("a", "unknown", (-1.5, 1.5), 2.0, None, 1000.0)
    assert joints["b"] == DescribedJoint("b", "unknown")  # no flag, no limit (as in MoveIt)


@pytest.mark.parametrize(("body", "pattern"), [
    ("joint_limits:\n  c:\n", r"joint_limits\.c: is empty; give its has_\*_limits flags and values"),
    ("joint_limits:\n  ~: {has_velocity_limits: true, max_velocity: 1}\n", r"joint_limits: None is not a joint name"),
])
def test_moveit_refuses_an_empty_joint_and_a_null_name(write, body, pattern):
    with pytest.raises(InputError, match=pattern):
        read_joint_limits(write("joint_limits.yaml", body))


@pytest.mark.parametrize(("body", "pattern"), [
    ("joint_limits:\n  a: {has_velocity_limits: yes please, max_velocity: 1}\n",
     r"joint_limits\.a\.has_velocity_limits: expected true or false, got 'yes please'"),
    ("joint_limits:\n  a: {has_velocity_limits: true}\n",
     r"joint_limits\.a\.max_velocity: missing: has_velocity_limits is true"),
    ("joint_limits:\n  a: {has_acceleration_limits: true, max_acceleration: 0}\n",
     r"joint_limits\.a\.max_acceleration: must be positive, got 0; for no limit set has_acceleration_limits: false"),
    ("joint_limits:\n  a: {has_jerk_limits: true, max_jerk: fast}\n",
     r"joint_limits\.a\.max_jerk: expected a number, got 'fast'"),
    ("joint_limits:\n  a: {has_position_limits: true, min_position: 2, max_position: 1}\n",
     r"joint_limits\.a\.min_position: 2 is above max_position 1"),
    ("joint_limits:\n  a: {max_acceleraton: 1}\n", r"joint_limits\.a\.max_acceleraton: unknown key; known: "),
    ("joint_limits:\n  a: 3\n", r"joint_limits\.a: expected a mapping"),
    ("joint_limits: [a, b]\n", r"joint_limits: expected a mapping from joint name to limits"),
    ("limits:\n  a: {}\n", r"expected a MoveIt joint_limits\.yaml"),
    ("joint_limits:\n  a: {has_velocity_limits: true]\n", r"invalid YAML: line 2, column 32: "),
])
def test_moveit_bad_files(write, body, pattern):
    path = write("jl.yaml", body)
    with pytest.raises(InputError, match=r"jl\.yaml: " + pattern) as exc:
        read_joint_limits(path)
    one_line(exc)


def test_yaml_goes_through_the_one_parse_function(write, monkeypatch):
    seen = []
    real = moveit.load

    def spy(text, source):
        seen.append(source)
        return real(text, source)

    monkeypatch.setattr(moveit, "load", spy)
    monkeypatch.setattr(ros, "load", spy)
    read_joint_limits(PUMA_MOVEIT)
    read_joint_trajectory(PUMA_ROS)
    assert seen == [str(PUMA_MOVEIT), str(PUMA_ROS)]


# ---------------------------------------------------------------------------
# merging


def own_limits(n: int, **given: dict[int, float | tuple[float, float]]) -> JointLimits:
    arrays = {"position_min": np.full(n, -np.inf), "position_max": np.full(n, np.inf),
              "velocity": np.full(n, np.inf), "acceleration": np.full(n, np.inf), "jerk": np.full(n, np.inf)}
    for quantity, values in given.items():
        for j, value in values.items():
            if quantity == "position":
                arrays["position_min"][j], arrays["position_max"][j] = value
            else:
                arrays[quantity][j] = value
    return JointLimits(**arrays)


def test_merge_converts_si_to_degrees():
    urdf_joints = {"j1": DescribedJoint("j1", "revolute", (-3.2, 3.2), 0.35)}
    limits, sources = merge_limits(("j1",), "deg", None, urdf_joints, None, urdf_source="arm.urdf")
    assert limits.velocity[0] == pytest.approx(0.35 * 180 / math.pi, rel=1e-12)
    assert limits.velocity[0] == pytest.approx(20.0535228, rel=1e-8)
    assert limits.position_min[0] == pytest.approx(-3.2 * 180 / math.pi, rel=1e-12)
    assert limits.position_max[0] == pytest.approx(3.2 * 180 / math.pi, rel=1e-12)
    assert np.isinf(limits.acceleration[0]) and np.isinf(limits.jerk[0])
    assert sources == {"j1": {"position": "arm.urdf", "velocity": "arm.urdf"}}


def test_merge_converts_si_to_millimetres():
    urdf_joints = {"z": DescribedJoint("z", "prismatic", (0.0, 0.25), 0.1)}
    limits, _ = merge_limits(("z",), "mm", None, urdf_joints, None)
    assert (limits.position_min[0], limits.position_max[0], limits.velocity[0]) == (0.0, 250.0, 100.0)


def test_merge_precedence_knot_file_then_moveit_then_urdf():
    joints = ("a", "b", "c")
    urdf_joints = {n: DescribedJoint(n, "revolute", (-1.0, 1.0), 0.5) for n in joints}
    moveit = {
        "a": DescribedJoint("a", "unknown", None, 0.25, 2.0, 10.0),
        "b": DescribedJoint("b", "unknown", (-0.5, 0.5), None, 3.0, None),
    }
    own = own_limits(3, velocity={0: 11.0}, jerk={1: 99.0}, position={2: (-10.0, 10.0)})
    limits, sources = merge_limits(joints, "rad", own, urdf_joints, moveit, urdf_source="r.urdf",
                                   moveit_source="jl.yaml")
    np.testing.assert_array_equal(limits.velocity, [11.0, 0.5, 0.5])
    np.testing.assert_array_equal(limits.acceleration, [2.0, 3.0, np.inf])
    np.testing.assert_array_equal(limits.jerk, [10.0, 99.0, np.inf])
    np.testing.assert_array_equal(limits.position_min, [-1.0, -0.5, -10.0])
    np.testing.assert_array_equal(limits.position_max, [1.0, 0.5, 10.0])
    assert sources == {
        "a": {"position": "r.urdf", "velocity": "knot file", "acceleration": "jl.yaml", "jerk": "jl.yaml"},
        "b": {"position": "jl.yaml", "velocity": "r.urdf", "acceleration": "jl.yaml", "jerk": "knot file"},
        "c": {"position": "knot file", "velocity": "r.urdf"},
    }


LEVELS = st.one_of(st.none(), st.floats(0.01, 100.0))
QUANTITIES = ("position", "velocity", "acceleration", "jerk")


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(LEVELS, LEVELS, LEVELS), min_size=4, max_size=4), st.booleans())
def test_merge_takes_the_first_source_that_sets_a_quantity(levels, with_moveit):
    # joint j carries only quantity j; levels[j] = (knot file, MoveIt, URDF) values in rad, None = not set
    joints = tuple(f"q{j}" for j in range(4))
    own: dict[str, dict[int, float | tuple[float, float]]] = {q: {} for q in QUANTITIES}
    urdf_joints = {"q0": DescribedJoint("q0", "revolute")}  # always names a joint, even with no values
    moveit: dict[str, DescribedJoint] = {}
    for j, (name, quantity) in enumerate(zip(joints, QUANTITIES, strict=True)):
        for value, where in zip(levels[j], ("own", "moveit", "urdf"), strict=True):
            if value is None:
                continue
            setting = (-value, value) if quantity == "position" else value
            if where == "own":
                own[quantity][j] = setting
            elif where == "moveit":
                moveit[name] = DescribedJoint(name, "unknown", **{quantity: setting})
            else:
                urdf_joints[name] = DescribedJoint(name, "revolute", **{quantity: setting})
    if not with_moveit or not moveit:
        moveit = None
    limits, sources = merge_limits(joints, "rad", own_limits(4, **own), urdf_joints, moveit,
                                   urdf_source="U", moveit_source="M")
    for j, (name, quantity) in enumerate(zip(joints, QUANTITIES, strict=True)):
        o, m, u = levels[j]
        candidates = ((o, "knot file"), (None if moveit is None else m, "M"), (u, "U"))
        expected, label = next(((v, s) for v, s in candidates if v is not None), (None, None))
        if limits is None:
            assert expected is None
            continue
        got = (limits.position_max if quantity == "position" else getattr(limits, quantity))[j]
        if expected is None:
            assert np.isinf(got) and quantity not in sources[name]
        else:
            assert got == expected and sources[name][quantity] == label


def test_merge_sample_files_in_degrees():
    limits, sources = merge_limits(PUMA_JOINTS, "deg", None, read_urdf(PUMA_URDF), read_joint_limits(PUMA_MOVEIT),
                                   urdf_source=str(PUMA_URDF), moveit_source=str(PUMA_MOVEIT))
    np.testing.assert_allclose(limits.velocity[:3], 0.35 * DEG, rtol=1e-12)
    assert limits.velocity[5] == pytest.approx(1.0 * DEG, rel=1e-12)  # MoveIt's override of the URDF
    assert sources["j1"]["velocity"] == str(PUMA_URDF)
    assert sources["j6"] == {"position": str(PUMA_URDF), "velocity": str(PUMA_MOVEIT)}
    assert sources["j1"]["acceleration"] == str(PUMA_MOVEIT)
    # the 35 s plan's peak velocity on j3 (about 45.7 deg/s) is beyond the limit; j2's (17.7) is not
    assert limits.velocity[2] < 45.0 and limits.velocity[1] > 18.0


def test_merge_of_nothing_keeps_the_knot_file():
    own = own_limits(2, velocity={0: 3.0})
    limits, sources = merge_limits(("a", "b"), "deg", own, None, None)
    assert limits.velocity[0] == 3.0 and sources == {"a": {"velocity": "knot file"}, "b": {}}
    assert merge_limits(("a", "b"), "deg", None, None, None) == (None, {"a": {}, "b": {}})


def test_merge_joint_missing_from_description_is_fine():
    limits, sources = merge_limits(("a", "b"), "rad", None, {"a": DescribedJoint("a", "continuous", None, 1.0)}, None)
    assert limits.velocity.tolist() == [1.0, math.inf] and sources["b"] == {}


def test_merge_refuses_a_description_naming_none_of_the_joints():
    urdf_joints = {f"arm_joint_{i}": DescribedJoint(f"arm_joint_{i}", "revolute") for i in range(40)}
    with pytest.raises(InputError, match=r"^robot\.urdf: names none of the knot table's joints: the table has "
                                         r"j1, j2; the file has arm_joint_0, .*\(32 more\)$") as exc:
        merge_limits(("j1", "j2"), "deg", None, urdf_joints, None, urdf_source="robot.urdf")
    assert len(one_line(exc)) < 300
    with pytest.raises(InputError, match=r"^jl\.yaml: names none of the knot table's joints \(joint names are "
                                         r"case-sensitive\)"):
        merge_limits(("j1",), "deg", None, None, {"J1": DescribedJoint("J1", "unknown")}, moveit_source="jl.yaml")


@pytest.mark.parametrize(("kind", "units", "pattern"), [
    ("prismatic", "deg", r"joint z: is prismatic \(a length\) but the knot table's units are 'deg' \(an angle\)"),
    ("revolute", "mm", r"joint z: is revolute \(an angle\) but the knot table's units are 'mm' \(a length\)"),
    ("continuous", "m", r"joint z: is continuous \(an angle\)"),
])
def test_merge_refuses_a_joint_kind_that_does_not_match_the_units(kind, units, pattern):
    with pytest.raises(InputError, match=r"^r\.urdf: " + pattern) as exc:
        merge_limits(("z",), units, None, {"z": DescribedJoint("z", kind, None, 1.0)}, None, urdf_source="r.urdf")
    one_line(exc)


def test_merge_needs_known_units_or_a_ros_scale():
    urdf_joints = {"a": DescribedJoint("a", "revolute", (-1.0, 1.0), 0.5)}
    with pytest.raises(InputError, match=r"^r\.urdf: units: '' has no known factor from SI.*ros_scale"):
        merge_limits(("a",), "", None, urdf_joints, None, urdf_source="r.urdf")
    limits, _ = merge_limits(("a",), "centideg", None, urdf_joints, None, ros_scale=math.pi / 18000)
    assert limits.velocity[0] == pytest.approx(0.5 * 18000 / math.pi, rel=1e-12)


# ---------------------------------------------------------------------------
# ROS JointTrajectory


def trajectory(time_style: str = "ros2", *, header: bool = True, times=((0, 0), (1, 500_000_000), (3, 0)),
               extra: str = "") -> str:
    sec, nano = ("sec", "nanosec") if time_style == "ros2" else ("secs", "nsecs")
    head = ("header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\n" if time_style == "ros2" else
            "header:\n  seq: 0\n  stamp:\n    secs: 0\n    nsecs: 0\n  frame_id: ''\n") if header else ""
    rows = ([0.0, 1.0], [0.5, 2.0], [1.0, -1.0])
    vel = ("[0.0, 0.1]", "[]", "[0.2, 0.0]")
    acc = ("[]", "[]", "[0.0, -0.3]")
    points = "".join(
        f"- positions: {list(r)}\n  velocities: {v}\n  accelerations: {a}\n  effort: []\n"
        f"  time_from_start:\n    {sec}: {t[0]}\n    {nano}: {t[1]}\n"
        for r, v, a, t in zip(rows, vel, acc, times, strict=True)
    )
    return f"{head}joint_names:\n- a\n- b\npoints:\n{points}{extra}"


def test_ros1_and_ros2_time_fields_give_the_same_table(write):
    two = read_joint_trajectory(write("ros2.yaml", trajectory("ros2")))
    one = read_joint_trajectory(write("ros1.yaml", trajectory("ros1")))
    bare = read_joint_trajectory(write("bare.yaml", trajectory("ros2", header=False)))
    for traj in (one, bare):
        assert traj.joint_names == two.joint_names == ("a", "b")
        np.testing.assert_array_equal(traj.times, two.times)
        np.testing.assert_array_equal(traj.positions, two.positions)
    np.testing.assert_array_equal(two.times, [0.0, 1.5, 3.0])
    np.testing.assert_array_equal(two.positions, [[0.0, 1.0], [0.5, 2.0], [1.0, -1.0]])


@given(st.integers(0, 10**6), st.integers(0, 10**9 - 1))
def test_ros1_and_ros2_time_agree(sec, nano):
    assert ros._time({"sec": sec, "nanosec": nano}, "f", "t") == ros._time({"secs": sec, "nsecs": nano}, "f", "t")
    assert ros._time({"sec": sec, "nanosec": nano}, "f", "t") == pytest.approx(sec + nano * 1e-9, rel=1e-15)


def test_start_and_end_states_come_from_the_first_and_last_points(write):
    traj = read_joint_trajectory(write("t.yaml", trajectory()))
    np.testing.assert_array_equal(traj.start_velocity, [0.0, 0.1])
    assert traj.start_acceleration is None  # an empty list is "not given"
    np.testing.assert_array_equal(traj.end_velocity, [0.2, 0.0])
    np.testing.assert_array_equal(traj.end_acceleration, [0.0, -0.3])
    bare = read_joint_trajectory(write("u.yaml", "joint_names: [a]\npoints:\n"
                                                 "- {positions: [0], time_from_start: {sec: 0, nanosec: 0}}\n"
                                                 "- {positions: [1], time_from_start: {sec: 2, nanosec: 0}}\n"))
    assert (bare.start_velocity, bare.start_acceleration, bare.end_velocity, bare.end_acceleration) == (None,) * 4


def test_units_default_to_rad_and_can_be_overridden(write):
    path = write("t.yaml", trajectory())
    assert read_joint_trajectory(path).units == "rad"
    assert read_joint_trajectory(path, units_override="deg").units == "deg"


def test_echo_separator_is_one_message(write):
    traj = read_joint_trajectory(write("t.yaml", trajectory(extra="---\n")))
    assert traj.times.tolist() == [0.0, 1.5, 3.0]
    with pytest.raises(InputError, match=r"t2\.yaml: holds 2 messages separated by ---; save one "
                                         r"\(ros2 topic echo --once"):
        read_joint_trajectory(write("t2.yaml", trajectory(extra="---\n") + trajectory(extra="---\n")))


def test_yaml_error_lines_match_the_file_after_a_separator(write):
    with pytest.raises(InputError, match=r"t\.yaml: invalid YAML: line 3, column \d+"):
        read_joint_trajectory(write("t.yaml", "---\njoint_names: [a\npoints: ]\n"))


def point(positions: str, sec="0", nano="0", extra: str = "") -> str:
    return f"- {{positions: {positions}, time_from_start: {{sec: {sec}, nanosec: {nano}}}{extra}}}\n"


@pytest.mark.parametrize(("points", "pattern"), [
    (point("[0, 0]", "1") + point("[1, 1]", "2"),
     r"points\[0\]\.time_from_start: the first point is at t = 1 s; a knot table starts at t = 0"),
    (point("[0, 0]") + point("[1, 1]", "2") + point("[2, 2]", "1"),
     r"points\[2\]\.time_from_start: t = 1 s is not after points\[1\] at t = 2 s"),
    (point("[0, 0]") + point("[1, 1]", "0"), r"points\[1\]\.time_from_start: t = 0 s is not after"),
    (point("[0, 0]") + point("[1, 1]", "1", "1000000000"),
     r"points\[1\]\.time_from_start\.nanosec: must be in \[0, 1000000000\), got 1000000000"),
    (point("[0, 0]") + point("[1, 1]", "1", "-1"), r"points\[1\]\.time_from_start\.nanosec: must be in"),
    (point("[0, 0]") + point("[1, 1]", "1.5"),
     r"points\[1\]\.time_from_start\.sec: expected a whole number, got 1\.5"),
    (point("[0, 0]") + point("[1, 1, 1]", "1"),
     r"points\[1\]\.positions: has 3 values but joint_names has 2"),
    (point("[0, .nan]") + point("[1, 1]", "1"), r"points\[0\]\.positions\[1\]: expected a finite number"),
    (point("[0, x]") + point("[1, 1]", "1"), r"points\[0\]\.positions\[1\]: expected a number, got 'x'"),
    (point("[0, 0]", extra=", velocities: [1]") + point("[1, 1]", "1"),
     r"points\[0\]\.velocities: has 1 values but joint_names has 2"),
    (point("[0, 0]") + point("[1, 1]", "1", extra=", accelerations: [0, .inf]"),
     r"points\[1\]\.accelerations\[1\]: expected a finite number"),
    (point("[0, 0]"), r"points: needs at least 2 points \(start and end\), got 1"),
    (point("[0, 0]") + "- {positions: [1, 1]}\n", r"points\[1\]\.time_from_start: missing"),
    (point("[0, 0]") + "- {positions: [1, 1], time_from_start: {sec: 1, nsecs: 0}}\n",
     r"points\[1\]\.time_from_start: expected \{sec, nanosec\} \(ROS 2\) or \{secs, nsecs\} \(ROS 1\)"),
    (point("[0, 0]") + point("[1, 1]", "1", extra=", speed: 1"), r"points\[1\]\.speed: unknown field"),
])
def test_ros_bad_points(write, points, pattern):
    path = write("bad.yaml", "joint_names: [a, b]\npoints:\n" + points)
    with pytest.raises(InputError, match=r"^.*bad\.yaml: " + pattern) as exc:
        read_joint_trajectory(path)
    one_line(exc)


@pytest.mark.parametrize(("text", "pattern"), [
    ("joint_names: []\npoints: []\n", r"joint_names: expected a non-empty list of joint names"),
    ("joint_names: [a, a]\npoints: []\n", r"joint_names: 'a' appears more than once"),
    ("joint_names: [a, 3]\npoints: []\n", r"joint_names\[1\]: expected a joint name, got 3"),
    ("joint_names: [a]\npoints: {}\n", r"points: expected a list of trajectory points"),
    ("joints: [a]\nknots: [[0], [1]]\n", r"expected a JointTrajectory: a mapping with joint_names and points"),
    ("joint_names: [a]\npoints: []\nunits: deg\n", r"units: unknown field; a JointTrajectory has header, "),
])
def test_ros_bad_documents(write, text, pattern):
    with pytest.raises(InputError, match=r"bad\.yaml: " + pattern):
        read_joint_trajectory(write("bad.yaml", text))


def test_sample_ros_file_reproduces_the_puma_knots():
    traj = read_joint_trajectory(PUMA_ROS)
    assert traj.joint_names == PUMA_JOINTS
    assert traj.units == "rad"
    np.testing.assert_array_equal(traj.times, np.arange(8) * 5.0)
    np.testing.assert_allclose(traj.positions, PUMA_DEG * math.pi / 180, rtol=1e-12, atol=0)
    for state in (traj.start_velocity, traj.start_acceleration, traj.end_velocity, traj.end_acceleration):
        np.testing.assert_array_equal(state, np.zeros(6))  # rest to rest, as the paper's problem
    assert PUMA_ROS.read_text(encoding="utf-8").rstrip().endswith("---")  # as ros2 topic echo prints it


def test_is_joint_trajectory():
    assert is_joint_trajectory({"joint_names": [], "points": [], "header": {}})
    assert not is_joint_trajectory({"joint_names": ["a"]})
    assert not is_joint_trajectory(["joint_names", "points"])
    assert not is_joint_trajectory(None)


# ---------------------------------------------------------------------------
# the module itself


def test_docstring_examples_run():
    attempted = 0
    for module in (units, io_urdf, moveit, ros, io_limits):
        result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert result.failed == 0, module.__name__
        attempted += result.attempted
    assert attempted >= 8


@pytest.mark.parametrize("module", [units, io_urdf, moveit, ros, io_limits], ids=lambda m: m.__name__)
def test_module_is_a_pure_library(module):
    tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
    imported = {alias.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
                for alias in node.names}
    imported |= {node.module.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module}
    assert not imported & {"typer", "rich", "click"}
    assert not [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", None) == "print"]
    assert sorted(module.__all__) == module.__all__ and all(hasattr(module, name) for name in module.__all__)
