"""The mobile manipulator as a MuJoCo model (MJCF), written from its Pinocchio model.

:func:`to_mjcf` walks the Pinocchio model of a :class:`~pinmm.system.model.MobileManipulator`
generically -- its joints (in id order), their placements, the bodies' inertias (a body's
inertia includes the links fixed to it, and the locked joints of a reduced model) and the
frames -- so that it serves the paper's two-link arm and any arm the model layer builds alike.
MuJoCo's ``qpos`` and ``qvel`` are then pinmm's q = [x, y, psi, theta_1 .. theta_n] and qd, in
the same order; ``mj_fullM`` is pinmm's M(q) and ``qfrc_bias`` is pinmm's h(q, qd) plus the
vehicle's weight m_B g e_y, to rounding (tests/test_mjcf.py checks both to 1e-9 at random
states). Frames and units as in pinmm: {S} X forward, Y up, gravity -g Y; lengths [m], masses
[kg], inertias [kg m^2], forces [N], torques [N m].

What each part of pinmm becomes:

* Bodies: one MuJoCo body per Pinocchio joint, nested as the joints are, at the joint's
  placement, with the joint's inertia (mass, CoM ``lever``, central inertia) as an explicit
  ``<inertial>`` (``inertiafromgeom="false"``: the stick-figure geoms carry no mass, and
  collisions are off). MuJoCo refuses a moving body whose mass or inertia is below mjMINVAL
  = 1e-15, and pinmm's links are point masses (zero central inertia): every principal moment
  below :data:`MIN_INERTIA` = 1e-12 kg m^2 is raised to it (and a mass below :data:`MIN_MASS`
  = 1e-12 kg to that). This is a tiny documented inertia, NOT exactly accounted for: it adds at
  most ``n_raised * MIN_INERTIA`` (2e-12 kg m^2 for the paper's arm) to entries of M and, for a
  planar motion about a principal axis, nothing to the bias forces -- a thousand times below
  the 1e-9 of the comparison. A raised mass (a massless moving link of a user's arm) adds
  about MIN_MASS g = 1e-11 N to the bias forces. The raised bodies are listed in the file's
  header comment.
* Joints: the root's composite PX-PY-RZ becomes the slide joints ``x``, ``y`` and the hinge
  ``psi`` of the vehicle body (MuJoCo composes the joints of one body in order, as Pinocchio's
  composite does); RX/RY/RZ and unaligned revolute joints become hinges, PX/PY/PZ and unaligned
  prismatic joints slides, with their Pinocchio names; no limits, damping, armature or
  stiffness (pinmm's dynamics has none). Any other joint type is refused (ModelError).
* Gravity: ``<option gravity>`` is the Pinocchio model's (0, -g, 0).
* Suspension and weight compensation: each spring-damper (the rear and front suspension and
  the user's :class:`~pinmm.system.forces.SpringDamper` elements) is a ``<general>`` actuator
  with a *site transmission* at its body point (x_body, 0) of {B} and ``refsite`` the world
  site ``road_datum`` at the origin of {S}, gear (0, 1, 0, 0, 0, 0). Its length is then exactly
  the world height of the point, Y_a = y + x_body sin psi, its velocity dY_a/dt =
  dy + x_body cos(psi) dpsi, and its force acts vertically in {S} at the point (generalized
  force [0, 1, x_body cos psi, 0, ..] F). With gain 1 and the affine bias
  (preload, -k, -c) the force is ``preload + ctrl - k Y_a - c dY_a``: with
  ``ctrl = k U + c dU`` this is pinmm's law preload + k (U - Y_a) + c (dU - dY_a) for the
  ``"exact"`` deflection, *exactly*, at any pitch. The actuators' preloads are the lever-rule
  static wheel loads of the suspension (0 for the user's springs): they sum to m_B g with zero
  moment about the CoM, so together they are exactly pinmm's weight compensation (the upward
  m_B g at the CoM, MODEL.md), and each suspension actuator's force is the wheel load N_i.
  Neither joint springs nor spring-damper tendons are exact: a joint spring acts on one
  coordinate (the suspension couples y and psi), and a fixed tendon's length is linear in q
  (y + x_body psi) with constant moment arms (x_body, not x_body cos psi); a spatial tendon's
  force follows the line between its sites, which tilts as the point moves horizontally.
  pinmm's default ``"small_angle"`` deflection (y + x_body psi with the moment arm
  x_body cos psi) is not a potential force, and no MuJoCo transmission has a moment arm that
  differs from the gradient of its length: with ``ctrl = k U + c dU`` the MJCF's suspension
  force differs from it by k x_body (psi - sin psi) + c x_body (1 - cos psi) dpsi (third and
  second order in psi). :func:`controls` gives the ctrl that makes it exact for either
  deflection and any road (a state-dependent input, set every step: ctrl = F_pinmm + k Y_a +
  c dY_a).
* Traction: pinmm prescribes x = v t exactly, the traction f at the rear axle (generalized
  force f [1, 0, b sin psi, 0, ..]) being the unknown that keeps xdd = 0. MuJoCo drives the x
  slide by a velocity actuator ``x_velocity`` (ctrl = v [m/s], force kv (v - dx) [N] on the
  slide): not exact -- dx follows v with the servo's lag (time constant about M_xx / kv,
  0.01 s by default, :data:`KV_PER_KG`), and the force acts along the slide, without the
  moment f b sin psi.
* Actuators, in order: ``x_velocity``; one per spring-damper (``suspension_rear``,
  ``suspension_front``, then ``spring_1``, ...); a motor ``tau1`` .. ``taun`` (gear 1, ctrl in
  [N m], unlimited) per arm joint.
* Sites: every Pinocchio BODY or OP frame (the vehicle, axles, links, end effector, ...), the
  spring points and ``road_datum``.

The file is plain text (``xml``); MuJoCo itself is needed only to load it
(:func:`load_mujoco`, the optional extra ``pinmm[mujoco]``).
"""

from __future__ import annotations

import math
import numbers
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

from .._checks import as_vector, optional_import, output_path
from ..errors import InputError, ModelError
from .forces import SpringDamper

__all__ = ["to_mjcf", "write_mjcf", "controls", "load_mujoco", "actuator_names",
           "MIN_MASS", "MIN_INERTIA", "KV_PER_KG", "ROOT_COORDINATES"]

#: Smallest mass [kg] of a moving MuJoCo body (MuJoCo refuses < 1e-15); a lighter one is raised.
MIN_MASS = 1e-12
#: Smallest principal moment of inertia [kg m^2] of a moving MuJoCo body; pinmm's point-mass
#: links (zero central inertia) are raised to it (see the module docstring for its effect).
MIN_INERTIA = 1e-12
#: Default gain of the x velocity actuator per kg of total mass [N s/m / kg] (a 0.01 s lag).
KV_PER_KG = 100.0
#: MuJoCo names of the root's three joints (pinmm's first three coordinates).
ROOT_COORDINATES = ("x", "y", "psi")

_HINGE = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0),
          "JointModelRZ": (0.0, 0.0, 1.0)}
_SLIDE = {"JointModelPX": (1.0, 0.0, 0.0), "JointModelPY": (0.0, 1.0, 0.0),
          "JointModelPZ": (0.0, 0.0, 1.0)}
_STICK_RADIUS = 0.02  # [m] of the stick-figure capsules (visual only)


def _num(x) -> str:
    return repr(float(x) + 0.0)  # + 0.0: no "-0.0"


def _vec(v) -> str:
    return " ".join(_num(x) for x in np.asarray(v, dtype=float).ravel())


def _quat(R) -> str:
    """MuJoCo's quaternion "w x y z" of the rotation matrix R."""
    x, y, z, w = pin.Quaternion(np.asarray(R, dtype=float)).coeffs()
    return _vec((w, x, y, z))


def _simple_joint(jm, name: str, source: str) -> tuple[str, tuple]:
    """("hinge" | "slide", axis) of a one-dof Pinocchio joint model."""
    kind = jm.shortname()
    if kind in _HINGE:
        return "hinge", _HINGE[kind]
    if kind in _SLIDE:
        return "slide", _SLIDE[kind]
    if kind in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        axis = tuple(float(a) for a in pin.JointModel(jm).extract().axis)
        return ("hinge" if "Revolute" in kind else "slide"), axis
    raise ModelError(f"{source}: joint {name!r} is a {kind}, which has no MJCF counterpart with "
                     "the same coordinates (supported: revolute and prismatic joints about a "
                     "fixed axis, and the root's composite of them)")


def _joints_of(model: pin.Model, j: int, root: bool, source: str) -> list[tuple]:
    """[(name, type, axis)] of the MuJoCo joints of Pinocchio joint ``j``."""
    name = model.names[j]
    jm = model.joints[j]
    if jm.shortname() != "JointModelComposite":
        return [(name, *_simple_joint(jm, name, source))]
    comp = jm.extract()
    subs = list(comp.joints)
    for k, placement in enumerate(comp.jointPlacements):
        if not placement.isIdentity(1e-15):
            raise ModelError(f"{source}: the composite joint {name!r} places its part {k} at "
                             f"{placement.translation.tolist()} m with a rotation: MuJoCo "
                             "composes the joints of one body in its own frame only")
    names = (list(ROOT_COORDINATES) if root and len(subs) == len(ROOT_COORDINATES)
             else [f"{name}_{k}" for k in range(len(subs))])
    return [(n, *_simple_joint(s, f"{name}[{k}]", source))
            for k, (n, s) in enumerate(zip(names, subs))]


def _inertial(inertia: pin.Inertia) -> tuple[dict, list[str]]:
    """The ``<inertial>`` attributes of a Pinocchio inertia, with mass and principal moments
    raised to MIN_MASS, MIN_INERTIA; and what was raised."""
    mass = float(inertia.mass)
    I = np.array(inertia.inertia, dtype=float)
    I = 0.5 * (I + I.T)
    raised = []
    if mass < MIN_MASS:
        raised.append(f"mass {mass:g} -> {MIN_MASS:g} kg")
        mass = MIN_MASS
    lam, V = np.linalg.eigh(I)
    if np.any(lam < MIN_INERTIA):
        raised.append(f"principal moments {np.round(lam, 15).tolist()} -> at least "
                      f"{MIN_INERTIA:g} kg m^2")
        I = (V * np.maximum(lam, MIN_INERTIA)) @ V.T if np.any(I) else MIN_INERTIA * np.eye(3)
    full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    return {"pos": _vec(inertia.lever), "mass": _num(mass), "fullinertia": _vec(full)}, raised


def _springs(mm) -> list[tuple[str, SpringDamper, float]]:
    """[(actuator name, element, preload of the actuator [N])]: the suspension (its preloads
    carry the vehicle's weight) and the user's SpringDamper elements (no preload)."""
    fs = mm.forces
    rear, front = fs.suspension
    out = [("suspension_rear", rear, rear.preload), ("suspension_front", front, front.preload)]
    weight = fs.weight.weight
    moment = sum(e.x_body * e.preload for e in fs.suspension)
    total = rear.preload + front.preload
    scale = max(1.0, weight)
    if abs(total - weight) > 1e-12 * scale or abs(moment) > 1e-12 * scale * max(
            1.0, *(abs(e.x_body) for e in fs.suspension)):
        raise ModelError(f"the suspension preloads ({rear.preload:g}, {front.preload:g}) N do "
                         f"not carry the vehicle's weight {weight:g} N with zero moment about "
                         f"the CoM (moment {moment:g} N m): they cannot stand for the weight "
                         "compensation")
    k = 0
    for e in fs.user:
        if isinstance(e, SpringDamper):
            k += 1
            out.append((f"spring_{k}", e, 0.0))
        else:
            raise InputError(f"force element {e!r} has no MJCF counterpart: only "
                             "pinmm.system.forces.SpringDamper elements are exported")
    return out


def actuator_names(mm) -> tuple[str, ...]:
    """The MJCF's actuators in order (MuJoCo's ``ctrl``): ``x_velocity`` [m/s], one per
    spring-damper (``suspension_rear``, ``suspension_front``, ``spring_1`` ..) [N], and
    ``tau1`` .. ``taun`` [N m], one per arm joint.

    mm: the :class:`~pinmm.system.model.MobileManipulator`.
    """
    n_arm = mm.model.nv - len(ROOT_COORDINATES)
    return (("x_velocity",) + tuple(name for name, _, _ in _springs(mm))
            + tuple(f"tau{i}" for i in range(1, n_arm + 1)))


def _stick(body: ET.Element, points, rgba: str) -> None:
    """Massless capsules from the body's origin to each point (visual only)."""
    for p in points:
        if np.linalg.norm(p) > 1e-9:
            ET.SubElement(body, "geom", {"type": "capsule", "size": _num(_STICK_RADIUS),
                                         "fromto": _vec(np.concatenate([np.zeros(3), p])),
                                         "rgba": rgba})


def to_mjcf(mm, *, kv: float | None = None, timestep: float = 1e-3) -> str:
    """The MJCF text of the mobile manipulator ``mm`` (see the module docstring).

    Args:
        mm: the :class:`~pinmm.system.model.MobileManipulator` (its Pinocchio model, force
            elements and parameters).
        kv: gain of the x velocity actuator [N s/m] (> 0); default :data:`KV_PER_KG` times the
            total mass.
        timestep: MuJoCo's time step [s] (> 0; integrator ``implicitfast``).

    Returns:
        The MJCF document (str). MuJoCo's qpos / qvel are pinmm's q / qd; the actuators are
        :func:`actuator_names`.

    Raises:
        InputError: kv or timestep not a finite number > 0, or a user force element that is
            not a SpringDamper.
        ModelError: a joint type without an MJCF counterpart, or joint ids not in depth-first
            order (MuJoCo numbers its dofs in the document's order).
    """
    model = mm.model
    source = getattr(mm, "urdf_source", "the model")
    for name, value in (("kv", kv), ("timestep", timestep)):
        if value is not None and not (isinstance(value, numbers.Real) and not isinstance(
                value, bool) and math.isfinite(value) and value > 0):
            raise InputError(f"{name} = {value!r} is invalid: must be a finite number > 0 "
                             f"[{'N s/m' if name == 'kv' else 's'}]")
    total_mass = sum(float(i.mass) for i in model.inertias)
    kv = KV_PER_KG * total_mass if kv is None else float(kv)
    springs = _springs(mm)

    root = ET.Element("mujoco", {"model": "pinmm_mobile_manipulator"})
    ET.SubElement(root, "compiler", {"angle": "radian", "inertiafromgeom": "false"})
    opt = ET.SubElement(root, "option", {"gravity": _vec(model.gravity.linear),
                                         "timestep": _num(timestep),
                                         "integrator": "implicitfast"})
    ET.SubElement(opt, "flag", {"contact": "disable"})
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", {"contype": "0", "conaffinity": "0", "group": "1"})
    ET.SubElement(default, "site", {"size": "0.01"})
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "site", {"name": "road_datum", "pos": "0 0 0"})

    children = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]].append(j)
    frames = {j: [] for j in range(model.njoints)}
    for f in model.frames:
        if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME) and f.parentJoint > 0:
            frames[f.parentJoint].append(f)
    root_id = mm.joint_id("root")
    raised_all, order = [], []
    site_names = {"road_datum"}

    def body_of(j: int, parent: ET.Element) -> None:
        order.append(j)
        M = model.jointPlacements[j]
        own = [f.name for f in frames[j] if f.type == pin.FrameType.BODY
               and f.placement.isIdentity(1e-15)]
        body = ET.SubElement(parent, "body", {"name": own[0] if own else model.names[j],
                                              "pos": _vec(M.translation),
                                              "quat": _quat(M.rotation)})
        attrs, raised = _inertial(model.inertias[j])
        if raised:
            raised_all.append(f"{body.get('name')}: " + "; ".join(raised))
        ET.SubElement(body, "inertial", attrs)
        for name, kind, axis in _joints_of(model, j, j == root_id, source):
            ET.SubElement(body, "joint", {"name": name, "type": kind, "axis": _vec(axis),
                                          "limited": "false"})
        sites = [(f.name, {"pos": _vec(f.placement.translation),
                           "quat": _quat(f.placement.rotation)}) for f in frames[j]]
        if j == root_id:
            sites += [(name, {"pos": _vec((e.x_body, 0.0, 0.0)), "rgba": "0.9 0.9 0.1 1"})
                      for name, e, _ in springs]
        for name, attrs in sites:
            if name in site_names:
                raise ModelError(f"{source}: two frames or spring points are named {name!r}: "
                                 "MJCF sites need distinct names")
            site_names.add(name)
            ET.SubElement(body, "site", {"name": name, **attrs})
        ends = [model.jointPlacements[c].translation for c in children[j]]
        ends += [f.placement.translation for f in frames[j]]
        _stick(body, ends, "0.25 0.45 0.75 1" if j == root_id else "0.9 0.55 0.1 1")
        for c in children[j]:
            body_of(c, body)

    for c in children[0]:
        body_of(c, world)
    if order != list(range(1, model.njoints)):
        raise ModelError(f"{source}: the joints are not numbered depth-first ({order}): "
                         "MuJoCo's dofs would not be pinmm's coordinates in order")

    act = ET.SubElement(root, "actuator")
    ET.SubElement(act, "velocity", {"name": "x_velocity", "joint": ROOT_COORDINATES[0],
                                    "kv": _num(kv)})
    for name, e, preload in springs:
        ET.SubElement(act, "general", {
            "name": name, "site": name, "refsite": "road_datum", "gear": "0 1 0 0 0 0",
            "gaintype": "fixed", "gainprm": "1", "biastype": "affine",
            "biasprm": _vec((preload, -e.k, -e.c))})
    arm = [j for j in range(1, model.njoints) if j != root_id]
    for i, j in enumerate(arm, 1):
        ET.SubElement(act, "motor", {"name": f"tau{i}", "joint": model.names[j], "gear": "1"})

    ET.indent(root)
    header = [
        f"Generated by pinmm from the Pinocchio model of {source} (pinmm.system.mjcf;",
        "regenerate it with the command pinmm export mujoco). qpos = pinmm's q "
        f"{list(ROOT_COORDINATES) + [model.names[j] for j in arm]}.",
        f"Gravity {model.gravity.linear.tolist()} m/s^2 in {{S}} (X forward, Y up).",
        f"ctrl: x_velocity = v [m/s] (a velocity servo, kv = {kv:g} N s/m: pinmm prescribes x",
        "exactly); suspension_* / spring_* = k U + c dU [N] (road height U [m] and rate dU",
        "[m/s] under the point; 0 on the flat road at rest; pinmm.system.mjcf.controls gives",
        "the value that is exact for either deflection), their force = the wheel load [N];",
        "tau* = joint torques [N m].",
        "Suspension deflection: exact geometry, y + x_body sin psi (pinmm's 'exact'; its default",
        "'small_angle' differs by k x_body (psi - sin psi) + c x_body (1 - cos psi) dpsi).",
        "Raised to MuJoCo's minimum (MIN_MASS = 1e-12 kg, MIN_INERTIA = 1e-12 kg m^2): "
        + ("; ".join(raised_all) if raised_all else "nothing") + "."]
    text = ET.tostring(root, encoding="unicode")
    comment = "\n     ".join(h.replace("--", "- -") for h in header)
    return f"<!-- {comment} -->\n{text}\n"


def write_mjcf(mm, path, text: str | None = None, **options):
    """Write :func:`to_mjcf` to ``path`` (an existing folder: pinmm creates none); returns the
    path (pathlib.Path).

    Args:
        mm: the :class:`~pinmm.system.model.MobileManipulator`.
        path: the file to write (str or path-like).
        text: the MJCF to write, when already made (default ``to_mjcf(mm, **options)``).
        options: ``kv`` [N s/m], ``timestep`` [s] of :func:`to_mjcf`.
    """
    text = to_mjcf(mm, **options) if text is None else text
    with output_path(path, "MJCF file") as out:
        out.write_text(text)
    return out


def controls(mm, q, qd, t: float = 0.0, tau=None) -> np.ndarray:
    """MuJoCo's ``ctrl`` (in :func:`actuator_names` order) that reproduces pinmm's forces at
    the state (q, qd) and time t: ``x_velocity`` = params.v [m/s]; each spring-damper's
    ctrl = F + k Y_a + c dY_a [N] with F pinmm's force of the element (its deflection law, its
    road, at time t) and Y_a = y + x_body sin psi, dY_a = dy + x_body cos(psi) dpsi the
    point's world height [m] and rate [m/s] (the actuator's length and velocity), so that the
    actuator's force preload + ctrl - k Y_a - c dY_a is exactly pinmm's (the preload added);
    the arm joints' ``tau`` [N m] (default zeros).

    Args:
        mm: the :class:`~pinmm.system.model.MobileManipulator`.
        q, qd: pinmm's state [m, m, rad, rad ..], [m/s, m/s, rad/s, rad/s ..] (MuJoCo's qpos,
            qvel).
        t: time [s] (the road and the user's elements may depend on it).
        tau: the arm joints' torques [N m] (n,), default zeros.
    """
    nv = mm.model.nv
    q, qd = as_vector(q, "q", nv), as_vector(qd, "qd", nv)
    n_arm = nv - len(ROOT_COORDINATES)
    tau = np.zeros(n_arm) if tau is None else as_vector(tau, "tau", n_arm)
    out = [float(mm.params.v)]
    for _, e, _ in _springs(mm):
        F = e.vertical_force(t, q[0], q[1], q[2], qd[0], qd[1], qd[2])
        s, ds = _exact(e).deflection_of(q[2], qd[2])  # the actuator's length is y + s
        out.append(F + e.k * (q[1] + s) + e.c * (qd[1] + ds))
    return np.concatenate([out, tau])


def _exact(e: SpringDamper) -> SpringDamper:
    """The spring-damper with the exact-geometry deflection (the MJCF's)."""
    return e if e.deflection == "exact" else SpringDamper(e.k, e.c, e.x_body, e.road, "exact")


def load_mujoco(mm, **options):
    """The ``mujoco.MjModel`` of :func:`to_mjcf` (needs the optional extra ``pinmm[mujoco]``).

    Args:
        mm: the :class:`~pinmm.system.model.MobileManipulator`.
        options: ``kv`` [N s/m], ``timestep`` [s] of :func:`to_mjcf`.

    Raises:
        MissingDependencyError: the ``mujoco`` package is not installed (an ImportError).
        ModelError: MuJoCo refuses the document (its message quoted).
    """
    mujoco = optional_import("mujoco", "mujoco", "loading the MJCF in MuJoCo")
    text = to_mjcf(mm, **options)
    try:
        return mujoco.MjModel.from_xml_string(text)
    except ValueError as exc:
        raise ModelError(f"MuJoCo refused the MJCF of {getattr(mm, 'urdf_source', mm)}: "
                         f"{exc}") from exc
