"""Pinocchio set up as a RobotModel is (armature, gravity, payload, locked joints): the independent dynamics reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from minjerk_cli.model.robot import RobotModel

__all__ = ["Reference"]


class Reference:
    """Pinocchio's model of the same URDF, set up as the RobotModel is (armature, gravity, payload, locks)."""

    def __init__(self, robot: RobotModel, path: Path):
        pin = pytest.importorskip("pinocchio")
        self.pin = pin
        model = pin.buildModelFromUrdf(str(path))
        locked = [model.getJointId(n) for n in model.names[1:] if n not in robot.joints]
        if locked:
            model = pin.buildReducedModel(model, locked, pin.neutral(model))
        self.ids = [model.getJointId(n) for n in robot.names]
        for column, jid in enumerate(self.ids):
            model.armature[model.joints[jid].idx_v] = robot.armature[robot.columns[column]]
        model.gravity.linear = np.array(robot.gravity)
        if robot.payload is not None:
            last = model.getJointId(robot.joints[-1])
            model.inertias[last] = model.inertias[last] + pin.Inertia(
                robot.payload.mass, np.array(robot.payload.com), np.zeros((3, 3)))
        self.model, self.data = model, model.createData()
        self.v = [model.joints[jid].idx_v for jid in self.ids]

    def config(self, row: np.ndarray) -> np.ndarray:
        out = np.zeros(self.model.nq)
        for value, jid in zip(row, self.ids, strict=True):
            joint = self.model.joints[jid]
            if joint.nq == 2:  # a continuous joint's configuration is (cos q, sin q)
                out[joint.idx_q:joint.idx_q + 2] = np.cos(value), np.sin(value)
            else:
                out[joint.idx_q] = value
        return out

    def tangent(self, row: np.ndarray) -> np.ndarray:
        out = np.zeros(self.model.nv)
        out[self.v] = row
        return out

    def rnea(self, q, qd, qdd) -> np.ndarray:
        return np.array([self.pin.rnea(self.model, self.data, self.config(a), self.tangent(b), self.tangent(c))[self.v]
                         for a, b, c in zip(q, qd, qdd, strict=True)])

    def rate(self, q, qd, qdd, qddd) -> np.ndarray:
        out = []
        for a, b, c, d in zip(q, qd, qdd, qddd, strict=True):
            dq, dv, da = self.pin.computeRNEADerivatives(self.model, self.data, self.config(a), self.tangent(b),
                                                         self.tangent(c))
            out.append((dq @ self.tangent(b) + dv @ self.tangent(c) + da @ self.tangent(d))[self.v])
        return np.array(out)
