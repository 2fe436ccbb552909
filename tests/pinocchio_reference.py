"""Pinocchio reference quantities in the paper's Newton-Euler (Craig) form, shared by
tests/test_paper.py and benchmarks/errata_table.py."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import pinmm

LOCAL = pin.ReferenceFrame.LOCAL


class CraigReference:
    """Pinocchio reference quantities for one parameter set."""

    def __init__(self, p: pinmm.Params):
        self.p = p
        self.mm = pinmm.MobileManipulator(p)
        model = self.mm.model.copy()
        j_root, j1, j2 = (model.getJointId(n) for n in ("root", "theta1", "theta2"))
        self.j1, self.j2 = j1, j2
        # {0}: on the vehicle at the joint-1 placement, with the vehicle's orientation
        self.f0 = model.addFrame(pin.Frame("test_base0", j_root, model.jointPlacements[j1],
                                           pin.FrameType.OP_FRAME))
        self.fc1 = model.addFrame(pin.Frame("test_c1", j1, pin.SE3(np.eye(3), np.array(
            [p.l1 / 2, 0.0, 0.0])), pin.FrameType.OP_FRAME))
        self.fc2 = model.addFrame(pin.Frame("test_c2", j2, pin.SE3(np.eye(3), np.array(
            [p.l2 / 2, 0.0, 0.0])), pin.FrameType.OP_FRAME))
        self.model, self.data = model, model.createData()

    def accelerations(self, q, qd, qdd):
        """Craig accelerations [m/s^2] (classical acceleration + g upward, local frame) of the
        origin of {0}, of {1}, of the link-1 mass point, of {2}, of the link-2 mass point."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, q, qd, qdd)
        pin.updateFramePlacements(m, d)
        up = np.array([0.0, self.p.g, 0.0])

        def frame(fid):
            return (pin.getFrameClassicalAcceleration(m, d, fid, LOCAL).linear
                    + d.oMf[fid].rotation.T @ up)

        def joint(jid):
            return (pin.getClassicalAcceleration(m, d, jid, LOCAL).linear
                    + d.oMi[jid].rotation.T @ up)

        return {"0": frame(self.f0), "1": joint(self.j1), "c1": frame(self.fc1),
                "2": joint(self.j2), "c2": frame(self.fc2)}
