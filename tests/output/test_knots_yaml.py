"""The knot table written back (knots_fitted.yaml, knots_retimed.yaml): loading it gives the table planned."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import minjerk_cli as mj
from minjerk_cli.model.robot import RobotModel
from minjerk_cli.output.knots_yaml import knots_yaml

ROOT = Path(__file__).resolve().parents[2]
TORQUE_SAMPLE = ROOT / "sample_knots" / "puma560_torque.yaml"


def test_a_table_with_a_urdf_model_names_it_and_its_dynamics(tmp_path):
    table = mj.load_knots(TORQUE_SAMPLE)
    path = tmp_path / "elsewhere" / "fitted.yaml"
    path.parent.mkdir()
    path.write_text(knots_yaml(table))
    again = mj.load_knots(path)
    np.testing.assert_array_equal(again.times, table.times)
    np.testing.assert_array_equal(again.values, table.values)
    assert Path(again.robot.source) == Path(table.robot.source).resolve()
    np.testing.assert_array_equal(again.robot.armature, table.robot.armature)


def test_a_model_built_by_hand_is_not_named(tmp_path):
    """A RobotModel with no URDF file behind it writes no urdf: line, so the table still loads."""
    robot = RobotModel(joints=("j1",), parents=(-1,), kinds=("revolute",), rotations=np.eye(3)[None],
                       translations=np.zeros((1, 3)), axes=[[0, 0, 1]], masses=[2.0], coms=[[0.5, 0, 0]],
                       inertias=np.zeros((1, 3, 3)), efforts=(10.0,))
    table = mj.Knots(times=[0.0, 1.0], values=[[0.0], [1.0]], sample_period=0.01, joints=("j1",), robot=robot)
    text = knots_yaml(table)
    assert "urdf:" not in text and "dynamics:" not in text
    path = tmp_path / "k.yaml"
    path.write_text(text)
    assert mj.load_knots(path).robot is None


def test_a_boundary_state_takes_what_it_took():
    assert mj.BoundaryState(None, np.zeros(2)).at_rest
    assert not mj.BoundaryState([0.0, 1.0], [0.0, 0.0]).at_rest
