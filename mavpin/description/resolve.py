"""Building the Pinocchio model of a vehicle and binding the extension specs to it.

* ``pin.buildModelFromXML(urdf_text, pin.JointModelFreeFlyer())`` builds the full model
  (Pinocchio skips the mavpin-namespaced elements); joint 1 is the free flyer of the root link.
* Rotor modes (thesis Table 3.1): ``"bodies"`` keeps rotor joints; ``"lumped"`` locks them at
  angle 0 with ``pin.buildReducedModel`` (their inertia merges into the parent body);
  ``"ignored"`` first sets the rotor bodies' inertias to zero, then locks them.
* Every rotor, wing and drag link is resolved to ``(parent_joint_id, placement)`` with
  ``placement`` the 4x4 pose in that joint's frame; an operational frame is added per rotor
  (``rotor:<name>`` = ``{ri}``) and per wing (``wing:<name>`` = ``{wα'}``), so that
  ``frame_id`` is valid in ``model``. Body drag uses the link's own BODY frame.
"""
from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile

import numpy as np
import pinocchio as pin

from .errors import VehicleFormatError, printable
from .extension import ExtensionSpec
from .types import BodyDrag, JointInfo, Rotor, Wing, frozen_array
from .urdf_tree import UrdfTree

ROTOR_MODES = ("bodies", "lumped", "ignored")


def rotor_frame_name(rotor_name: str) -> str:
    """Name of the operational frame ``{ri}`` added for a rotor."""
    return f"rotor:{rotor_name}"


def wing_frame_name(wing_name: str) -> str:
    """Name of the operational frame ``{wα'}`` added for a wing."""
    return f"wing:{wing_name}"


@contextlib.contextmanager
def _stderr_collected():
    """Collect what is written to the process's standard error (file descriptor 2) meanwhile.

    urdfdom, Pinocchio's URDF reader, logs its complaints there itself, quoting names from the
    file raw (control characters included); they are collected so that mavpin can report them
    (escaped) instead. The lines are in the yielded list after the ``with`` block.
    """
    lines: list[str] = []
    try:
        saved = os.dup(2)
    except OSError:  # no standard error to redirect
        yield lines
        return
    with tempfile.TemporaryFile() as tmp:
        sys.stderr.flush()
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(tmp.read(1 << 16).decode("utf-8", "replace").splitlines())


def build_model(urdf_text: str, tree: UrdfTree, ext: ExtensionSpec, mode: str) -> pin.Model:
    """The Pinocchio model for ``mode`` (free-flyer root, gravity ``(0, 0, −g)`` in ``{s}``).

    A URDF that urdfdom reports an error about (e.g. a visual geometry it cannot read, which it
    would skip) is refused with urdfdom's words, escaped; its warnings are passed on, escaped.
    """
    failure = None
    with _stderr_collected() as said:
        try:
            full = pin.buildModelFromXML(urdf_text, pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as e:  # urdfdom's own complaint, after our checks
            failure = e
    said = [line.strip() for line in said if line.strip() and not line.strip().startswith("at line")]
    errors = [re.sub(r"^Error:\s*", "", line) for line in said if not line.startswith("Warning:")]
    for line in said:
        if line.startswith("Warning:"):
            sys.stderr.write(printable(f"{tree.file.name if tree.file else 'URDF'}: urdfdom: {line}") + "\n")
    if failure is not None or errors:
        link = next((m.group(1) for line in errors for m in [re.search(r"Link \[(.*?)\]", line)] if m), None)
        where = f'<link name="{link}">' if link in tree.links else "<robot>"
        line_no = tree.links[link].line if link in tree.links else None
        what = "; ".join(errors) or str(failure)
        raise VehicleFormatError(tree.file, where, None,
                                 f"urdfdom, Pinocchio's URDF reader, cannot read the URDF: {what} "
                                 "(a URDF tool would skip or reject this part; fix it)", line_no)
    rotor_joint_ids = [full.getJointId(r.joint) for r in ext.rotors if r.joint is not None]
    if mode == "bodies" or not rotor_joint_ids:
        model = full
    else:
        if mode == "ignored":
            for jid in rotor_joint_ids:
                full.inertias[jid] = pin.Inertia.Zero()
        model = pin.buildReducedModel(full, sorted(rotor_joint_ids), pin.neutral(full))
    model.gravity = pin.Motion(np.array([0.0, 0.0, -ext.gravity]), np.zeros(3))
    check_mass_matrix(model, tree, mode)
    return model


MASS_MATRIX_RTOL = 1e-14


def check_mass_matrix(model: pin.Model, tree: UrdfTree, mode: str) -> None:
    """The joint-space mass matrix at the neutral configuration must be positive definite.

    A joint that moves no mass or inertia (e.g. a rotor link without ``<inertial>`` in
    ``"bodies"`` mode) makes forward dynamics undefined; the joint carrying the null direction
    is named. Threshold: smallest eigenvalue ``≤ 1e−14 ×`` largest.
    """
    M = pin.crba(model, model.createData(), pin.neutral(model))
    M = 0.5 * (M + M.T)
    w, V = np.linalg.eigh(M)
    if w[0] > MASS_MATRIX_RTOL * max(w[-1], 1e-300):
        return
    k = int(np.argmax(np.abs(V[:, 0])))
    jid = next(j for j in range(1, model.njoints)
               if model.joints[j].idx_v <= k < model.joints[j].idx_v + model.joints[j].nv)
    name = model.names[jid]
    if jid == 1:
        raise VehicleFormatError(tree.file, f'<link name="{tree.root}">', float(w[0]),
                                 f'the vehicle (rotors="{mode}") has a singular mass matrix along the '
                                 "free-flyer: it needs a positive mass and a full inertia", tree.links[tree.root].line)
    spec = tree.joints[name]
    raise VehicleFormatError(tree.file, f'<joint name="{name}">', float(w[0]),
                             f'joint "{name}" moves no mass or inertia about its axis (mass-matrix '
                             f"eigenvalue {w[0]:.3g}, rotors=\"{mode}\"): forward dynamics is undefined; "
                             f'give link "{spec.child}" (or a link below it) an <inertial>', spec.line)


def _body_frame(model: pin.Model, link: str, tree: UrdfTree, element) -> tuple[int, pin.Frame]:
    if not model.existFrame(link, pin.BODY):
        raise element.error(f'link "{link}" has no frame in the Pinocchio model', link)
    fid = model.getFrameId(link, pin.BODY)
    return fid, model.frames[fid]


def _add_frame(model: pin.Model, name: str, parent_frame: int, T_joint: np.ndarray, element) -> int:
    """Add an OP_FRAME at pose ``T_joint`` in the parent joint of ``parent_frame``."""
    if model.existFrame(name):
        raise element.error(f'frame name "{name}" is already used in the model; rename the '
                            "rotor/wing or the link", name)
    f = model.frames[parent_frame]
    return model.addFrame(pin.Frame(name, f.parentJoint, parent_frame, pin.SE3(T_joint),
                                    pin.FrameType.OP_FRAME))


def resolve_rotors(model: pin.Model, tree: UrdfTree, ext: ExtensionSpec, mode: str) -> tuple[Rotor, ...]:
    out = []
    for r in ext.rotors:
        if r.joint is not None and mode == "bodies":
            jid = model.getJointId(r.joint)
            parent, T = jid, np.eye(4)
            parent_frame = model.getFrameId(r.joint, pin.JOINT)
            joint_id = jid
        else:
            # Frame rotor, or a locked rotor joint: {ri} is (link frame) · T_link_r at angle 0.
            parent_frame, f = _body_frame(model, r.link, tree, r.element)
            parent, T = f.parentJoint, f.placement.homogeneous @ r.T_link_r
            joint_id = None
        fid = _add_frame(model, rotor_frame_name(r.name), parent_frame, T, r.element)
        out.append(Rotor(
            name=r.name, kind="joint" if r.joint is not None else "frame", joint_name=r.joint,
            link_name=r.link, parent_joint_id=int(parent), joint_id=joint_id,
            placement=frozen_array(T), axis=frozen_array(r.axis), direction=r.direction,
            spin=r.spin, k_thrust=frozen_array(r.k_thrust), k_drag=frozen_array(r.k_drag),
            speed_min=r.speed_min, speed_max=r.speed_max, motor=ext.rotor_motors.get(r.name),
            frame_id=int(fid), flow=r.flow))
    return tuple(out)


def resolve_wings(model: pin.Model, tree: UrdfTree, ext: ExtensionSpec) -> tuple[Wing, ...]:
    out = []
    for w in ext.wings:
        fid_link, f = _body_frame(model, w.link, tree, w.element)
        link = tree.links[w.link]
        T_lw = np.eye(4)
        T_lw[:3, :3] = w.R_link_w
        if link.T_com is not None:
            T_lw[:3, 3] = link.T_com[:3, 3]
        T = f.placement.homogeneous @ T_lw
        fid = _add_frame(model, wing_frame_name(w.name), fid_link, T, w.element)
        slip = None
        if w.slipstream_rotor is not None:
            fr = model.frames[model.getFrameId(rotor_frame_name(w.slipstream_rotor))]
            jr = fr.parentJoint
            slip = fr.placement.homogeneous
            if jr != f.parentJoint:  # a rotor body on a joint of the wing's body (at angle 0)
                slip = model.jointPlacements[jr].homogeneous @ slip
            slip = frozen_array(slip)
        out.append(Wing(name=w.name, link_name=w.link, parent_joint_id=int(f.parentJoint),
                        placement=frozen_array(T), area=w.area,
                        chord=w.chord, span=w.span, aero=w.aero, frame_id=int(fid),
                        slipstream_rotor=w.slipstream_rotor, slipstream_fraction=w.slipstream_fraction,
                        slipstream_placement=slip))
    return tuple(out)


def resolve_body_drag(model: pin.Model, tree: UrdfTree, ext: ExtensionSpec) -> tuple[BodyDrag, ...]:
    out = []
    for d in ext.body_drag:
        fid, f = _body_frame(model, d.link, tree, d.element)
        out.append(BodyDrag(link_name=d.link, parent_joint_id=int(f.parentJoint),
                            placement=frozen_array(f.placement.homogeneous),
                            linear=frozen_array(d.linear), quadratic=frozen_array(d.quadratic),
                            angular_linear=frozen_array(d.angular_linear),
                            angular_quadratic=frozen_array(d.angular_quadratic), frame_id=int(fid)))
    return tuple(out)


def joint_infos(model: pin.Model, tree: UrdfTree, ext: ExtensionSpec) -> tuple[JointInfo, ...]:
    """A :class:`JointInfo` per non-root joint of ``model``, in Pinocchio order.

    role: ``rotor`` (a rotor joint), ``tilt`` (a revolute/continuous joint that carries a rotor
    or wing in its subtree), ``arm`` (any other); ``servo`` its ``<mavpin:servo>``, if any. Limits come from the URDF ``<limit>``
    (``effort="0"``/``velocity="0"``, as written by some exporters for "unspecified", mean no limit).
    """
    rotor_by_joint = {r.joint: r for r in ext.rotors if r.joint is not None}
    carried = {r.link for r in ext.rotors} | {w.link for w in ext.wings}
    out = []
    for jid in range(2, model.njoints):
        name = model.names[jid]
        spec = tree.joints[name]
        if name in rotor_by_joint:
            role, motor = "rotor", ext.rotor_motors.get(rotor_by_joint[name].name)
        else:
            motor = ext.joint_motors.get(name)
            role = ("tilt" if spec.type in ("revolute", "continuous")
                    and carried & set(tree.subtree_links(name)) else "arm")
        bounded = spec.type in ("revolute", "prismatic")
        lower = spec.lower if bounded and spec.lower is not None else -np.inf
        upper = spec.upper if bounded and spec.upper is not None else np.inf
        effort = spec.effort if spec.effort else np.inf
        velocity = spec.velocity if spec.velocity else np.inf
        j = model.joints[jid]
        out.append(JointInfo(name=name, joint_id=jid, idx_q=j.idx_q, nq=j.nq, idx_v=j.idx_v,
                             role=role, motor=motor, lower=float(lower), upper=float(upper),
                             effort=float(effort), velocity=float(velocity), servo=ext.servos.get(name)))
    return tuple(out)


__all__ = ["ROTOR_MODES", "build_model", "resolve_rotors", "resolve_wings", "resolve_body_drag",
           "joint_infos", "rotor_frame_name", "wing_frame_name"]
