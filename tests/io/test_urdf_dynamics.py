"""Reading a URDF with inertias into a RobotModel: the tree, the merged fixed links, the checks, ``dynamics:``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from minjerk_cli.errors import InputError
from minjerk_cli.io.urdf import read_urdf
from minjerk_cli.io.urdf_dynamics import has_inertials, read_robot_model
from minjerk_cli.io.yaml import load
from minjerk_cli.model.robot import RobotModel

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "sample_knots"
PUMA_URDF = SAMPLES / "puma560_dynamics.urdf"
UR5_URDF = ROOT / "tests" / "data" / "ur5_tree.urdf"
GANTRY_URDF = ROOT / "tests" / "data" / "gantry_mixed.urdf"
REFERENCE = ROOT.parent / "shared" / "reference" / "puma560_dynamics.yaml"

INERTIA = '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>'


def urdf(tmp_path: Path, body: str, name: str = "arm.urdf") -> Path:
    path = tmp_path / name
    path.write_text(f'<robot name="arm">{body}</robot>', encoding="utf-8")
    return path


def link(name: str, mass: float | str = 1.0, origin: str = "", inertia: str = INERTIA) -> str:
    return f'<link name="{name}"><inertial>{origin}<mass value="{mass}"/>{inertia}</inertial></link>'


def joint(name: str, parent: str, child: str, kind: str = "revolute", extra: str = "") -> str:
    limit = '<limit lower="-1" upper="1" velocity="1" effort="10"/>' if kind in ("revolute", "prismatic") else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<axis xyz="0 0 1"/>{limit}{extra}</joint>')


def arm(tmp_path: Path, forearm: str | None = None, extra: str = "") -> Path:
    """base -> shoulder (j1) -> forearm (j2), with ``forearm`` replacing the forearm link."""
    return urdf(tmp_path, '<link name="base"/>' + link("upper") + (forearm or link("forearm"))
                + joint("j1", "base", "upper") + joint("j2", "upper", "forearm") + extra)


def rot(axis: str, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]), "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
            "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])}[axis]


def joint_poses(robot: RobotModel, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each joint frame's (rotation, origin) in the root link's frame at ``q`` (tree order, revolute only)."""
    poses: list[tuple[np.ndarray, np.ndarray]] = []
    for i, parent in enumerate(robot.parents):
        r0, p0 = (np.eye(3), np.zeros(3)) if parent < 0 else poses[parent]
        a = robot.axes[i]
        k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        turn = np.eye(3) + np.sin(q[i]) * k + (1 - np.cos(q[i])) * k @ k
        poses.append((r0 @ robot.rotations[i] @ turn, r0 @ robot.translations[i] + p0))
    return poses


# ---------------------------------------------------------------------------
# the shipped PUMA 560


def test_puma_reads_as_six_revolute_joints_with_the_rated_efforts():
    robot = read_robot_model(PUMA_URDF)
    assert robot.joints == robot.names == ("j1", "j2", "j3", "j4", "j5", "j6")
    assert robot.parents == (-1, 0, 1, 2, 3, 4)
    assert robot.efforts == (97.6, 186.4, 89.4, 24.2, 20.1, 21.3)
    np.testing.assert_allclose(robot.masses, [0.0, 17.4, 4.8, 0.82, 0.34, 0.09])
    np.testing.assert_array_equal(robot.armature, np.zeros(6))
    assert has_inertials(PUMA_URDF) and not has_inertials(SAMPLES / "puma560.urdf")


def test_puma_keeps_the_ranges_and_efforts_of_the_kinematic_urdf_but_not_its_speeds():
    dynamic, kinematic = read_urdf(PUMA_URDF), read_urdf(SAMPLES / "puma560.urdf")
    assert dynamic.keys() == kinematic.keys()
    for name, joint in dynamic.items():
        assert joint.position == kinematic[name].position
        assert joint.velocity is None  # velocity="0": unlimited, so the 7 s sample is feasible


def test_puma_urdf_is_the_reference_dh_model():
    """Joint frames and link centres of mass in the world equal the standard DH model of the reference."""
    yaml = pytest.importorskip("yaml")
    if not REFERENCE.exists():
        pytest.skip("the shared reference parameters are not beside this checkout")
    links = yaml.safe_load(REFERENCE.read_text())["links"]
    robot = read_robot_model(PUMA_URDF)
    for q in np.random.default_rng(0).uniform(-3, 3, (5, 6)):
        frame, origin = rot("x", 0.0), np.array([0.0, 0.0, 0.6604])
        poses = joint_poses(robot, q)
        for i, entry in enumerate(links):
            d, a, alpha = entry["dh"]
            np.testing.assert_allclose(poses[i][1], origin, atol=1e-12)  # joint i at DH frame i-1
            frame, origin = frame @ rot("z", q[i]), origin + frame @ rot("z", q[i]) @ np.array([a, 0, d])
            frame = frame @ rot("x", alpha)
            if entry["mass"] > 0:
                world_com = poses[i][0] @ robot.coms[i] + poses[i][1]
                np.testing.assert_allclose(world_com, frame @ np.array(entry["com"]) + origin, atol=1e-12)
                published = np.diag(entry["inertia"])
                mine = frame.T @ poses[i][0] @ robot.inertias[i] @ poses[i][0].T @ frame
                if i != 2:  # link 3's is the nearest consistent one (the URDF's comment)
                    np.testing.assert_allclose(mine, published, atol=1e-12)


def test_the_knot_file_with_dynamics_reads_into_the_model():
    from minjerk_cli.io.knot_file import _TOP_LEVEL_KEYS

    source = SAMPLES / "puma560_torque.yaml"
    doc = load(source.read_text(), str(source))
    assert set(doc) - set(_TOP_LEVEL_KEYS) <= {"dynamics"}  # the one key the loader is to learn
    robot = read_robot_model(source.parent / doc["urdf"], joints=doc["joints"], dynamics=doc["dynamics"],
                             dynamics_source=str(source))
    gears, rotor = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686], [200e-6] * 3 + [33e-6] * 3
    np.testing.assert_allclose(robot.armature, np.square(gears) * rotor, rtol=1e-5)  # six digits
    np.testing.assert_array_equal(robot.gravity, [0, 0, -9.81])


# ---------------------------------------------------------------------------
# the tree and the merged fixed links


def test_fixed_links_merge_into_the_bodies_pinocchio_builds():
    pin = pytest.importorskip("pinocchio")
    robot = read_robot_model(UR5_URDF)
    model = pin.buildModelFromUrdf(str(UR5_URDF))
    for i, name in enumerate(robot.joints):
        body = model.inertias[model.getJointId(name)]
        assert robot.masses[i] == pytest.approx(body.mass, rel=1e-14)
        np.testing.assert_allclose(robot.coms[i], body.lever, atol=1e-14)
        np.testing.assert_allclose(robot.inertias[i], body.inertia, atol=1e-14)
    # the forearm carries the camera branch, the last joint the flange chain with the sensor and gripper
    assert robot.masses[2] == pytest.approx(2.275 + 0.3 + 0.2)
    assert robot.masses[5] == pytest.approx(0.1879 + 0.25 + 0.9)


def test_merging_is_the_parallel_axis_theorem(tmp_path):
    turned = '<origin xyz="0 0 0" rpy="0 0 1.5707963267948966"/>'
    tool = link("tool", 2.0, '<origin xyz="0.1 0 0"/>', '<inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="2"/>')
    path = urdf(tmp_path, '<link name="base"/>' + link("arm", 1.0, '<origin xyz="0 0 0.3"/>', INERTIA) + tool
                + joint("j1", "base", "arm")
                + f'<joint name="mount" type="fixed"><parent link="arm"/><child link="tool"/>{turned}</joint>')
    robot = read_robot_model(path)
    # the tool turned a quarter about z: its centre at (0, 0.1, 0), its x moment now about y
    com = (1.0 * np.array([0, 0, 0.3]) + 2.0 * np.array([0, 0.1, 0])) / 3.0
    assert robot.masses[0] == 3.0
    np.testing.assert_allclose(robot.coms[0], com, atol=1e-15)
    expected = np.diag([0.01, 0.01, 0.01]) + np.diag([2.0, 1.0, 2.0])
    for m, c in ((1.0, np.array([0, 0, 0.3])), (2.0, np.array([0, 0.1, 0]))):
        d = c - com
        expected += m * (d @ d * np.eye(3) - np.outer(d, d))
    np.testing.assert_allclose(robot.inertias[0], expected, atol=1e-14)


def test_joints_pick_and_order_the_columns_and_lock_the_rest():
    robot = read_robot_model(GANTRY_URDF, joints=["pitch", "rail", "extend", "swivel"])
    assert robot.joints == ("rail", "swivel", "pitch", "extend")  # tree order, whatever the file's
    assert robot.names == ("pitch", "rail", "extend", "swivel")
    assert robot.kinds == ("prismatic", "continuous", "revolute", "prismatic")
    assert robot.masses[3] == pytest.approx(1.1)  # the locked finger rides on the slider
    np.testing.assert_allclose(robot.axes[3], np.array([0, 0.6, 1.6]) / np.linalg.norm([0, 0.6, 1.6]))
    np.testing.assert_allclose(robot.effort_limits(), [120, 500, 300, 80])


def test_zero_effort_means_no_limit(tmp_path):
    path = urdf(tmp_path, '<link name="base"/>' + link("a") + '<joint name="j1" type="continuous"><parent '
                'link="base"/><child link="a"/><limit effort="0" velocity="1"/></joint>')
    robot = read_robot_model(path)
    assert robot.efforts == (None,) and robot.effort_limits().tolist() == [np.inf]
    np.testing.assert_array_equal(robot.axes[0], [1, 0, 0])  # the URDF's default axis


# ---------------------------------------------------------------------------
# hostile URDFs: one line naming the file and the field


HOSTILE = {
    "negative mass": (dict(forearm=link("forearm", -1.0)), r"link forearm: inertial\.mass: must be a finite number "
                                                           r">= 0 \[kg\], got -1"),
    "not positive": (dict(forearm=link("forearm", 1.0, inertia='<inertia ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" '
                                                               'izz="1"/>')),
                     r"link forearm: inertial\.inertia: is not positive semi-definite"),
    "triangle": (dict(forearm=link("forearm", 1.0, inertia='<inertia ixx="0.066" ixy="0" ixz="0" iyy="0.086" '
                                                           'iyz="0" izz="0.0125"/>')),
                 r"link forearm: inertial\.inertia: principal moments \[0\.0125, 0\.066, 0\.086\] break the triangle "
                 "inequality"),
    "no mass": (dict(forearm='<link name="forearm"><inertial>' + INERTIA + '</inertial></link>'),
                r"link forearm: inertial\.mass: missing"),
    "text mass": (dict(forearm=link("forearm", "heavy")), r"link forearm: inertial\.mass: expected a number, got "
                                                          "'heavy'"),
    "no ixy": (dict(forearm=link("forearm", 1.0, inertia='<inertia ixx="1" iyy="1" ixz="0" iyz="0" izz="1"/>')),
               r"link forearm: inertial\.inertia: ixy missing"),
    "two inertials": (dict(forearm='<link name="forearm"><inertial><mass value="1"/>' + INERTIA + '</inertial>'
                                   '<inertial><mass value="1"/>' + INERTIA + '</inertial></link>'),
                      r"link forearm: has 2 <inertial> elements"),
    "short xyz": (dict(forearm=link("forearm", 1.0, '<origin xyz="1 2"/>')),
                  r"link forearm: inertial: origin\.xyz: expected three numbers, got '1 2'"),
    "cycle off the root": (dict(extra=link("c") + link("d") + joint("j3", "c", "d") + joint("j4", "d", "c")),
                           r"links c, d are not reached from the root link base: their joints form a cycle"),
    "two roots": (dict(extra=link("stray")), r"2 links have no parent joint \(base, stray\)"),
    "two parents": (dict(extra=joint("j3", "base", "forearm")), r"link forearm: is the child of both joint j2 and "
                                                                 "joint j3"),
    "unknown link": (dict(extra=joint("j3", "forearm", "hand")), r"joint j3: child: link 'hand' is not a <link>"),
    "floating": (dict(extra=link("hand") + joint("j3", "forearm", "hand", "floating")),
                 r"joint j3: type: floating joints are not supported"),
    "zero axis": (dict(extra=link("hand") + '<joint name="j3" type="continuous"><parent link="forearm"/><child '
                                            'link="hand"/><axis xyz="0 0 0"/></joint>'),
                  r"joint j3: axis\.xyz: is the zero vector"),
    "bad limit": (dict(extra=link("hand") + '<joint name="j3" type="revolute"><parent link="forearm"/><child '
                                            'link="hand"/><limit lower="2" upper="1" effort="1" velocity="1"/></joint>'),
                  r"joint j3: limit\.lower: 2 is above limit\.upper 1"),
    "duplicate joint": (dict(extra=link("hand") + joint("j2", "forearm", "hand")), r"joint j2: appears more than once"),
}


@pytest.mark.parametrize("case", list(HOSTILE))
def test_hostile_urdfs_are_refused_in_one_line(tmp_path, case):
    parts, message = HOSTILE[case]
    path = arm(tmp_path, **parts)
    with pytest.raises(InputError, match=message) as info:
        read_robot_model(path)
    assert str(info.value).startswith(str(path)) and "\n" not in str(info.value)


def test_a_cycle_with_no_root(tmp_path):
    path = urdf(tmp_path, link("a") + link("b") + joint("j1", "a", "b") + joint("j2", "b", "a"))
    with pytest.raises(InputError, match="the joints form a cycle"):
        read_robot_model(path)


def test_a_urdf_without_inertials_says_they_are_missing(tmp_path):
    with pytest.raises(InputError, match="no link has an <inertial>: the inertials are missing") as info:
        read_robot_model(SAMPLES / "puma560.urdf")
    assert info.value.keyword == "urdf"


@pytest.mark.parametrize("text, message", [
    ('<!DOCTYPE r [<!ENTITY a "b">]><robot name="r"/>', "DOCTYPE or ENTITY declaration"),
    ('<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="r"><xacro:property name="a" value="1"/></robot>',
     "is a xacro file"),
    ("<robot><link name='a'>", "invalid XML"),
    ("<sdf/>", "expected a URDF with a <robot> root element"),
])
def test_unsafe_or_malformed_files_are_refused_as_the_limits_reader_refuses_them(tmp_path, text, message):
    path = tmp_path / "bad.urdf"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match=message):
        read_robot_model(path)
    with pytest.raises(InputError, match=message):
        has_inertials(path)
    with pytest.raises(InputError, match=message):
        read_urdf(path)


def test_unknown_fixed_and_repeated_joints_are_refused():
    with pytest.raises(InputError, match=r"joint 'elbow': is not a joint of the URDF; its moving joints: j1, j2, j3, "
                                         r"j4, j5, j6") as info:
        read_robot_model(PUMA_URDF, joints=["j1", "elbow"])
    assert info.value.keyword == "joints"
    with pytest.raises(InputError, match="joint 'tool_flange': is a fixed joint in the URDF"):
        read_robot_model(PUMA_URDF, joints=["tool_flange"])
    with pytest.raises(InputError, match="joint 'j2': is named twice"):
        read_robot_model(PUMA_URDF, joints=["j1", "j2", "j2"])


def test_a_driven_mimic_joint_is_refused(tmp_path):
    path = arm(tmp_path, extra=link("hand") + joint("j3", "forearm", "hand", extra='<mimic joint="j2"/>'))
    with pytest.raises(InputError, match="joint j3: is a mimic joint"):
        read_robot_model(path)
    assert read_robot_model(path, joints=["j1", "j2"]).names == ("j1", "j2")  # locked, it is fine


# ---------------------------------------------------------------------------
# the knot file's dynamics: section


def test_dynamics_section_sets_armature_gravity_and_payload():
    robot = read_robot_model(PUMA_URDF, joints=["j2", "j1", "j3", "j4", "j5", "j6"],
                             dynamics={"armature": [2.0, 1.0, 0, 0, 0, 0], "gravity": [0, -9.8, 0],
                                       "payload": {"mass": 1.5, "com": [0, 0, 0.1]}})
    np.testing.assert_array_equal(robot.armature, [1.0, 2.0, 0, 0, 0, 0])  # tree order
    np.testing.assert_array_equal(robot.gravity, [0, -9.8, 0])
    assert robot.payload.mass == 1.5 and robot.payload.com == (0, 0, 0.1)
    masses, moments, _ = robot.bodies()
    assert masses[-1] == pytest.approx(0.09 + 1.5)
    mapped = read_robot_model(PUMA_URDF, dynamics={"armature": {"j2": 2.0}})
    np.testing.assert_array_equal(mapped.armature, [0, 2.0, 0, 0, 0, 0])


@pytest.mark.parametrize("dynamics, message", [
    ({"friction": 1}, r"knots\.yaml: dynamics\.friction: unknown field; known fields: armature, gravity, payload"),
    ({"armature": [1, 2]}, r"knots\.yaml: dynamics\.armature: has 2 values but the table has 6 joints"),
    ({"armature": {"j7": 1}}, r"dynamics\.armature\.j7: is not a joint of the model"),
    ({"armature": {"j1": -1}}, r"dynamics\.armature\.j1: must be >= 0"),
    ({"armature": 3}, r"dynamics\.armature: expected a list"),
    ({"gravity": [0, -9.8]}, r"dynamics\.gravity: has 2 values but the table has 3"),
    ({"gravity": [0, "down", 0]}, r"dynamics\.gravity\[1\]: expected a number"),
    ({"payload": {"com": [0, 0, 1]}}, r"dynamics\.payload\.mass: missing"),
    ({"payload": {"mass": -2}}, r"dynamics\.payload\.mass: must be >= 0"),
    ({"payload": {"mass": 1, "inertia": 1}}, r"dynamics\.payload\.inertia: unknown field"),
    ({"payload": 3}, r"dynamics\.payload: expected a mapping"),
    ([1, 2], r"knots\.yaml: dynamics: expected a mapping"),
])
def test_bad_dynamics_sections_name_the_knot_file_and_the_field(dynamics, message):
    with pytest.raises(InputError, match=message):
        read_robot_model(PUMA_URDF, dynamics=dynamics, dynamics_source="knots.yaml")


def test_the_model_validates_itself():
    robot = read_robot_model(PUMA_URDF)
    fields = {f: getattr(robot, f) for f in robot.__dataclass_fields__}
    with pytest.raises(InputError, match="joint j1: axis: must be a unit vector"):
        RobotModel(**{**fields, "axes": np.tile([0.0, 0.0, 2.0], (6, 1))})
    with pytest.raises(InputError, match="joint j2: parent: index 3 is not an earlier joint"):
        RobotModel(**{**fields, "parents": (-1, 3, 1, 2, 3, 4)})
    with pytest.raises(InputError, match="joint j1: effort: must be a positive number or None"):
        RobotModel(**{**fields, "efforts": (-1.0,) + robot.efforts[1:]})
    with pytest.raises(InputError, match="joint j1: rotation: is not a rotation matrix"):
        RobotModel(**{**fields, "rotations": np.tile(np.diag([1.0, 1.0, -1.0]), (6, 1, 1))})
    with pytest.raises(InputError, match="joint 'j9': is not a moving joint of the robot"):
        robot.with_columns(["j9"])
    assert not robot.masses.flags.writeable
