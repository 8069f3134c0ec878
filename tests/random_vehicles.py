"""Random vehicles as real URDF text with mavpin elements, for the conformance suite.

Every vehicle has a random body (mass, COM offset, full inertia) and 1–8 rotors, each attached in
one of five ways: a rotor body on the body, on a tilt link, on an arm link (revolute, continuous
or prismatic arm, possibly with a tilt link on the arm), or a massless frame rotor on any of
those links. Axes are random unit vectors, joint origins are offset (rotor axes do not pass
through the body origin), rotors are non-axisymmetric (``I_xx ≠ I_yy``, products of inertia), and
some rotors and tilt joints carry DC motors; some vehicles have a fixed wing, wings on tilt links
(tilt-wings) and body drag; some tilt links are pure frames (no inertia) carrying a rotor body. Inertias are valid: positive definite and satisfying
the triangle inequality, built from the second moments of a random mass distribution.

``random_vehicle(rng, name)`` returns the URDF text; ``write_random_vehicles(dir, n, seed)`` writes
``n`` files and returns their paths. Everything is seeded.
"""
from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np

NS = "https://mavpin.readthedocs.io/urdf/1"


def _f(x) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.atleast_1d(x))


def _rotation(rng) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    return Q if np.linalg.det(Q) > 0 else -Q


def _unit(rng) -> np.ndarray:
    a = rng.normal(size=3)
    return a / np.linalg.norm(a)


def random_inertia(rng, mass: float, size: float, axisymmetric: bool = False) -> np.ndarray:
    """A rotational inertia about the COM [kg·m²] of a body of ``mass`` and extent ``size`` [m].

    Principal moments ``(b+c, a+c, a+b)`` from positive second moments ``a, b, c`` satisfy the
    triangle inequality strictly; a random rotation gives products of inertia.
    """
    s = mass * size**2 * rng.uniform(0.05, 1.0, size=3)
    if axisymmetric:
        s[1] = s[0]
    principal = np.array([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
    R = _rotation(rng)
    return R @ np.diag(principal) @ R.T


def _inertial(rng, mass: float, size: float) -> str:
    com = rng.uniform(-0.3, 0.3, size=3) * size
    I = random_inertia(rng, mass, size)
    return (f'<inertial><origin xyz="{_f(com)}" rpy="0 0 0"/><mass value="{mass:.17g}"/>'
            f'<inertia ixx="{I[0, 0]:.17g}" ixy="{I[0, 1]:.17g}" ixz="{I[0, 2]:.17g}" '
            f'iyy="{I[1, 1]:.17g}" iyz="{I[1, 2]:.17g}" izz="{I[2, 2]:.17g}"/></inertial>')


def _origin(rng, reach: float) -> str:
    return f'<origin xyz="{_f(rng.uniform(-reach, reach, size=3))}" rpy="{_f(rng.uniform(-np.pi, np.pi, 3))}"/>'


class _Builder:
    def __init__(self, rng, name):
        self.rng, self.name = rng, name
        # a second stream for later additions, so that the main stream (and every vehicle
        # drawn from it) stays as it was
        state = int(rng.bit_generator.state["state"]["state"]) % 2**63  # read, not drawn
        self.rng2 = np.random.default_rng([zlib.crc32(name.encode()), state])
        self.links, self.joints, self.ext = [], [], []

    def link(self, name, mass, size, massless=False):
        inertial = "" if massless else _inertial(self.rng, mass, size)
        self.links.append(f'<link name="{name}">{inertial}</link>')

    def joint(self, name, kind, parent, child, reach):
        limit = ('<limit lower="-3" upper="3" effort="100" velocity="100"/>'
                 if kind in ("revolute", "prismatic") else "")
        self.joints.append(f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
                           f'<child link="{child}"/>{_origin(self.rng, reach)}'
                           f'<axis xyz="{_f(_unit(self.rng))}"/>{limit}</joint>')

    def rotor_params(self):
        rng = self.rng
        k_l = rng.uniform(2e-6, 8e-6, size=3) if rng.random() < 0.3 else rng.uniform(2e-6, 8e-6)
        k_d = rng.uniform(1e-8, 5e-8, size=3) if rng.random() < 0.3 else rng.uniform(1e-8, 5e-8)
        return (f'spin="{rng.choice([-1, 1])}" k_thrust="{_f(k_l)}" k_drag="{_f(k_d)}" '
                f'speed_max="{rng.uniform(800, 1200):.6g}"')

    def motor(self, attr):
        if self.rng.random() < 0.5:
            self.ext.append(f'<mavpin:motor {attr} resistance="{self.rng.uniform(0.05, 2):.6g}" '
                            f'torque_constant="{self.rng.uniform(0.005, 0.05):.6g}"/>')

    def text(self) -> str:
        body = "\n  ".join(self.links + self.joints + self.ext)
        return f'<?xml version="1.0"?>\n<robot name="{self.name}" xmlns:mavpin="{NS}">\n  {body}\n</robot>\n'


def random_vehicle(rng: np.random.Generator, name: str = "random") -> str:
    """URDF text of one random vehicle (see module doc)."""
    b = _Builder(rng, name)
    b.link("base_link", rng.uniform(0.5, 3.0), 0.3)
    n_rotors = int(rng.integers(1, 9))
    for i in range(n_rotors):
        carrier = "base_link"
        how = rng.choice(["body", "tilt", "arm", "arm_tilt", "frame"], p=[0.3, 0.2, 0.15, 0.15, 0.2])
        if how in ("arm", "arm_tilt") or (how == "frame" and rng.random() < 0.4):
            kind = rng.choice(["revolute", "continuous", "prismatic"])
            b.link(f"arm{i}", rng.uniform(0.05, 0.3), 0.2)
            b.joint(f"arm{i}_joint", kind, carrier, f"arm{i}", 0.3)
            b.motor(f'joint="arm{i}_joint"')
            carrier = f"arm{i}"
        if how in ("tilt", "arm_tilt") or (how == "frame" and rng.random() < 0.4):
            # a pure-frame (massless) tilt link when a rotor body hangs below it
            b.link(f"tilt{i}", rng.uniform(0.02, 0.2), 0.1,
                   massless=how != "frame" and b.rng2.random() < 0.25)
            b.joint(f"tilt{i}_joint", rng.choice(["revolute", "continuous"]), carrier, f"tilt{i}", 0.3)
            b.motor(f'joint="tilt{i}_joint"')
            carrier = f"tilt{i}"
        if how == "frame":
            b.ext.append(f'<mavpin:rotor name="rotor{i}" link="{carrier}" '
                         f'xyz="{_f(rng.uniform(-0.2, 0.2, 3))}" rpy="{_f(rng.uniform(-np.pi, np.pi, 3))}" '
                         f'axis="{_f(_unit(rng))}" {b.rotor_params()}/>')
        else:
            b.link(f"rotor{i}", rng.uniform(0.005, 0.05), 0.12)
            b.joint(f"rotor{i}_joint", rng.choice(["continuous", "revolute"], p=[0.8, 0.2]),
                    carrier, f"rotor{i}", 0.3)
            b.ext.append(f'<mavpin:rotor name="rotor{i}" joint="rotor{i}_joint" '
                         f'direction="{rng.choice([-1, 1])}" {b.rotor_params()}/>')
        b.motor(f'rotor="rotor{i}"')
    _aerodynamics(b)
    return b.text()


def _aerodynamics(b: _Builder) -> None:
    """Sometimes a fixed wing link (merged into the body by Pinocchio) or a wing on a tilt link,
    and body drag on a random link: exercises the closed-form aero hooks of ``mavpin.aero``."""
    rng = b.rng
    links = [ln.split('"')[1] for ln in b.links]
    if rng.random() < 0.3:
        b.link("wing", rng.uniform(0.05, 0.3), 0.3)
        b.joints.append(f'<joint name="wing_joint" type="fixed"><parent link="base_link"/>'
                        f'<child link="wing"/>{_origin(rng, 0.2)}</joint>')
        links.append("wing")
    for link in [ln for ln in links if ln == "wing" or (ln.startswith("tilt") and rng.random() < 0.3)]:
        b.ext.append(f'<mavpin:wing name="{link}_wing" link="{link}" area="{rng.uniform(0.05, 0.3):.6g}" '
                     f'chord="{rng.uniform(0.1, 0.3):.6g}" rpy="{_f(rng.uniform(-0.3, 0.3, 3))}">'
                     f'<mavpin:analytic CL0="{rng.uniform(0, 0.3):.6g}" CL_q="{rng.uniform(0, 5):.6g}" '
                     f'Cm_alpha="{rng.uniform(-0.5, 0):.6g}" CY_beta="{rng.uniform(-0.5, 0):.6g}" '
                     f'Cn_r="{rng.uniform(-0.2, 0):.6g}"/></mavpin:wing>')
    if rng.random() < 0.3:
        link = links[int(rng.integers(len(links)))]
        b.ext.append(f'<mavpin:body_drag link="{link}" linear="{_f(rng.uniform(0, 0.1, 3))}" '
                     f'quadratic="{_f(rng.uniform(0, 0.05, 3))}" '
                     f'angular_linear="{_f(rng.uniform(0, 0.01, 3))}" '
                     f'angular_quadratic="{_f(rng.uniform(0, 0.005, 3))}"/>')


def write_random_vehicles(directory: Path, n: int, seed: int) -> list[Path]:
    """Write ``n`` random vehicles ``random_000.urdf``… into ``directory``; returns the paths."""
    rng = np.random.default_rng(seed)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for k in range(n):
        path = directory / f"random_{k:03d}.urdf"
        path.write_text(random_vehicle(rng, f"random_{k:03d}"))
        paths.append(path)
    return paths


def vehicle_features(vehicle) -> set[str]:
    """What a loaded vehicle exercises, for asserting that a random set covers every case: joint
    roles (``tilt``, ``arm``, …), rotor kinds (``rotor``, ``frame``), ``motor`` (a rotor with a
    motor), ``wing``, ``body_drag``, ``input`` (input-speed rotors), ``pure_frame_link`` (a
    massless link below the base)."""
    out = {j.role for j in vehicle.joints} | {r.kind for r in vehicle.rotors}
    out |= {"motor"} if any(r.motor for r in vehicle.rotors) else set()
    out |= {"wing"} if vehicle.wings else set()
    out |= {"body_drag"} if vehicle.body_drag else set()
    out |= {"input"} if vehicle.input_rotors else set()
    out |= {"pure_frame_link"} if any(
        vehicle.model.inertias[j].mass == 0.0 for j in range(2, vehicle.model.njoints)) else set()
    return out
