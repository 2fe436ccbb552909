"""Pinocchio: analytical derivatives are wrong for a JointModelComposite root (PX, PY, RZ).

Standalone reproducer (depends on ``pinocchio`` and ``numpy`` only). It builds the same planar
system twice:

* COMPOSITE: the base body hangs on ONE joint, ``JointModelComposite(PX, PY, RZ)``;
* SERIAL:    the base body hangs on a chain ``PX -> PY -> RZ`` (massless carriages);

each with one revolute (RZ) link on the base. Both models have the same q = v layout
[x, y, psi, theta] (all vector-space joints, so q + h e is a valid perturbation), and
``pin.rnea`` is identical for the two (checked to 1e-12). The script then compares

* ``pin.computeRNEADerivatives``: dtau/dq and dtau/dv, and
* ``pin.computeForwardKinematicsDerivatives`` + ``pin.getPointClassicAccelerationDerivatives``
  (tip point of the link, LOCAL_WORLD_ALIGNED): d(acc)/dq and d(acc)/dv,

with central finite differences (step 1e-6) of ``pin.rnea`` and of
``pin.forwardKinematics`` + ``pin.getFrameClassicalAcceleration``, and prints
max |analytical - FD| per column for both models. It also prints the smallest case found:
a composite (PX, RZ) carrying a point mass at its origin, at rest, whose exact dtau/dq is 0.

Exit code: 0 if every analytical derivative of the composite model matches finite differences
to 1e-6 (defect fixed), 1 if one does not (defect present), 2 if the reproducer itself is
inconclusive (the two models' RNEA or kinematics differ, or the SERIAL model's derivatives do
not match finite differences either).

Usage: python composite_joint_derivatives.py
"""

import sys

import numpy as np
import pinocchio as pin

TOL = 1e-6          # analytical vs finite differences, absolute
SAME_TOL = 1e-12    # composite vs serial model, RNEA and kinematics
H = 1e-6            # central finite-difference step
NAMES = ("x", "y", "psi", "theta")

GRAVITY = np.array([0.0, -9.81, 0.0])               # planar system in the XY plane
BASE = pin.Inertia(20.0, np.array([0.05, 0.02, 0.0]), np.diag([0.1, 0.2, 2.0]))
ARM_BASE = pin.SE3(np.eye(3), np.array([0.2, 0.2, 0.0]))   # link joint, in the base frame
LINK = pin.Inertia(4.0, np.array([0.35, 0.0, 0.0]), np.diag([0.0, 0.05, 0.05]))
TIP = pin.SE3(np.eye(3), np.array([0.7, 0.0, 0.0]))        # point on the link, link frame


def add_link(model, base_joint):
    link = model.addJoint(base_joint, pin.JointModelRZ(), ARM_BASE, "link")
    model.appendBodyToJoint(link, LINK, pin.SE3.Identity())
    model.gravity = pin.Motion(GRAVITY, np.zeros(3))
    return model, link


def composite_model():
    root = pin.JointModelComposite(3)
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelPY())
    root.addJoint(pin.JointModelRZ())
    model = pin.Model()
    base = model.addJoint(0, root, pin.SE3.Identity(), "base")
    model.appendBodyToJoint(base, BASE, pin.SE3.Identity())
    return add_link(model, base)


def serial_model():
    model = pin.Model()
    jx = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "base_x")
    jy = model.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "base_y")
    base = model.addJoint(jy, pin.JointModelRZ(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(base, BASE, pin.SE3.Identity())
    return add_link(model, base)


def tip_acceleration(model, data, link, q, v, a):
    """Classical acceleration of the tip point, world-aligned axes [m/s^2]."""
    pin.forwardKinematics(model, data, q, v, a)
    return pin.getFrameClassicalAcceleration(model, data, link, TIP,
                                             pin.LOCAL_WORLD_ALIGNED).linear.copy()


def central_fd(f, x):
    cols = [(f(x + H * e) - f(x - H * e)) / (2 * H) for e in np.eye(x.size)]
    return np.column_stack(cols)


def column_errors(model, link, q, v, a):
    """max |analytical - FD| per column, for each derivative (dict name -> array(nv))."""
    data = model.createData()
    dtau_dq, dtau_dv, _ = pin.computeRNEADerivatives(model, data, q, v, a)
    dtau_dq, dtau_dv = dtau_dq.copy(), dtau_dv.copy()
    pin.computeForwardKinematicsDerivatives(model, data, q, v, a)
    # returns (dv/dq, da/dq, da/dv, da/da) of the point's velocity v and acceleration a
    acc = pin.getPointClassicAccelerationDerivatives(model, data, link, TIP,
                                                     pin.LOCAL_WORLD_ALIGNED)
    dacc_dq, dacc_dv = acc[1].copy(), acc[2].copy()

    fd = model.createData()
    checks = {
        "RNEA dtau/dq": (dtau_dq, central_fd(lambda x: pin.rnea(model, fd, x, v, a), q)),
        "RNEA dtau/dv": (dtau_dv, central_fd(lambda x: pin.rnea(model, fd, q, x, a), v)),
        "tip acc d/dq": (dacc_dq, central_fd(
            lambda x: tip_acceleration(model, fd, link, x, v, a), q)),
        "tip acc d/dv": (dacc_dv, central_fd(
            lambda x: tip_acceleration(model, fd, link, q, x, a), v)),
    }
    return {k: np.max(np.abs(an - num), axis=0) for k, (an, num) in checks.items()}


def minimal_case():
    """Smallest case: composite (PX, RZ), a point mass m at its origin, at rest, gravity -g Y.
    tau = rnea = (0, 0) for EVERY x and psi (the weight is vertical, the mass sits on the
    rotation axis), so the exact dtau/dq is zero. Returns Pinocchio's dtau/dq."""
    root = pin.JointModelComposite(2)
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelRZ())
    model = pin.Model()
    j = model.addJoint(0, root, pin.SE3.Identity(), "base")
    model.appendBodyToJoint(j, pin.Inertia(2.0, np.zeros(3), np.zeros((3, 3))),
                            pin.SE3.Identity())
    model.gravity = pin.Motion(GRAVITY, np.zeros(3))
    data, z = model.createData(), np.zeros(2)   # keep data alive: the results view it
    return pin.computeRNEADerivatives(model, data, z, z, z)[0].copy()


def main():
    print(f"pinocchio {pin.__version__}, numpy {np.__version__}, python "
          f"{sys.version.split()[0]}")
    rng = np.random.default_rng(20260101)
    q, v, a = rng.uniform(-1, 1, 4), rng.normal(size=4), rng.normal(size=4)
    print("q =", np.array2string(q, precision=4), " v =", np.array2string(v, precision=4),
          " a =", np.array2string(a, precision=4))

    (mc, link_c), (ms, link_s) = composite_model(), serial_model()
    dc, ds = mc.createData(), ms.createData()
    same = max(np.max(np.abs(pin.rnea(mc, dc, q, v, a) - pin.rnea(ms, ds, q, v, a))),
               np.max(np.abs(tip_acceleration(mc, dc, link_c, q, v, a)
                             - tip_acceleration(ms, ds, link_s, q, v, a))))
    print(f"same system: max |rnea, tip acc (composite - serial)| = {same:.1e}")

    ec, es = column_errors(mc, link_c, q, v, a), column_errors(ms, link_s, q, v, a)
    print("\nmax |analytical - central FD| per column (h = 1e-6)")
    print(f"{'':14s}{'model':>11s}" + "".join(f"{n:>11s}" for n in NAMES))
    for k in ec:
        for label, e in (("composite", ec[k]), ("serial", es[k])):
            print(f"{k:14s}{label:>11s}" + "".join(f"{x:11.2e}" for x in e))
    dq_min = minimal_case()
    print("\nminimal case: composite(PX, RZ), point mass 2 kg at its origin, q = v = a = 0.\n"
          "  rnea = 0 for every q, so dtau/dq = 0 exactly; computeRNEADerivatives returns "
          f"{dq_min.round(12).tolist()} (m g = {2.0 * 9.81:.2f} N)")
    err_c = max(float(np.max(e)) for e in ec.values())
    err_s = max(float(np.max(e)) for e in es.values())
    if same > SAME_TOL or err_s > TOL:
        verdict, code = ("INCONCLUSIVE (composite and serial models differ, or the serial "
                         "model's derivatives are off too)"), 2
    elif err_c > TOL:
        verdict, code = "DEFECT PRESENT", 1
    else:
        verdict, code = "FIXED", 0
    print(f"\nsummary: composite max error {err_c:.2e}, serial max error {err_s:.2e}, "
          f"tolerance {TOL:.0e} -> {verdict}")
    return code


if __name__ == "__main__":
    sys.exit(main())
