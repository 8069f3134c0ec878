"""Small vehicle files for the description tests (written programmatically, then mutated).

``quad_urdf()`` is a minimal valid quadrotor with four continuous rotor joints and all the
mavpin elements; ``tilt_urdf()`` adds a tilting rotor, a massless rotor and a wing. Tests
mutate one thing with ``str.replace`` and check the loader's reaction.
"""
from __future__ import annotations

from pathlib import Path

NS = "https://mavpin.readthedocs.io/urdf/1"

ARM = 0.2
ROTOR_XYZ = [(ARM, 0, 0.02), (0, ARM, 0.02), (-ARM, 0, 0.02), (0, -ARM, 0.02)]
BASE_MASS = 1.0
ROTOR_MASS = 0.01


def _inertial(mass, ixx, iyy, izz, xyz="0 0 0"):
    return (f'<inertial><origin xyz="{xyz}" rpy="0 0 0"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>')


def quad_urdf(extra: str = "") -> str:
    """A valid quadrotor URDF with mavpin elements (rotor names rotor0..rotor3)."""
    links = [f'<link name="base_link">{_inertial(BASE_MASS, 0.01, 0.01, 0.018)}</link>']
    joints, mav = [], []
    for i, xyz in enumerate(ROTOR_XYZ):
        links.append(f'<link name="rotor{i}_link">{_inertial(ROTOR_MASS, 2e-6, 2e-6, 3e-6)}</link>')
        joints.append(
            f'<joint name="rotor{i}_joint" type="continuous"><parent link="base_link"/>'
            f'<child link="rotor{i}_link"/><origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" rpy="0 0 0"/>'
            f'<axis xyz="0 0 1"/></joint>')
        spin = 1
        direction = 1 if i % 2 == 0 else -1
        mav.append(f'<mavpin:rotor name="rotor{i}" joint="rotor{i}_joint" spin="{spin}" '
                   f'direction="{direction}" k_thrust="3.8e-6" k_drag="2.2e-8" speed_max="1000"/>')
        mav.append(f'<mavpin:motor rotor="rotor{i}" resistance="0.2" torque_constant="0.01"/>')
    mav.append('<mavpin:vehicle air_density="1.2" gravity="9.8"/>')
    mav.append('<mavpin:body_drag link="base_link" linear="0.1 0.1 0.2" quadratic="0.01"/>')
    body = "\n  ".join(links + joints + mav)
    return (f'<?xml version="1.0"?>\n<robot name="test_quad" xmlns:mavpin="{NS}">\n  {body}\n'
            f"  {extra}\n</robot>\n")


def tilt_urdf() -> str:
    """Base + tilting arm (revolute about y) carrying a rotor, a massless rotor, a fixed wing."""
    return f'''<?xml version="1.0"?>
<robot name="test_tilt" xmlns:mavpin="{NS}">
  <link name="base_link">{_inertial(2.0, 0.02, 0.03, 0.04, "0.01 0 0")}</link>
  <link name="arm_link">{_inertial(0.1, 1e-4, 1e-4, 1e-4, "0 0 0.05")}</link>
  <joint name="tilt_joint" type="revolute"><parent link="base_link"/><child link="arm_link"/>
    <origin xyz="0.3 0 0" rpy="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="2" velocity="3"/></joint>
  <link name="prop_link">{_inertial(0.02, 3e-6, 3e-6, 5e-6)}</link>
  <joint name="prop_joint" type="continuous"><parent link="arm_link"/><child link="prop_link"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0"/><axis xyz="0 0 2"/></joint>
  <link name="wing_link">{_inertial(0.3, 0.01, 0.002, 0.011, "0.02 0.1 0")}</link>
  <joint name="wing_joint" type="fixed"><parent link="base_link"/><child link="wing_link"/>
    <origin xyz="0 0.1 0.05" rpy="0 0.05 0"/></joint>
  <link name="arm2_link">{_inertial(0.05, 1e-5, 1e-5, 1e-5)}</link>
  <joint name="arm2_joint" type="prismatic"><parent link="base_link"/><child link="arm2_link"/>
    <origin xyz="-0.2 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.1" effort="0" velocity="1"/></joint>
  <mavpin:rotor name="tilted" joint="prop_joint" spin="1" direction="-1" k_thrust="1e-5" k_drag="1e-7"
                speed_min="10" speed_max="900"/>
  <mavpin:rotor name="fixed" link="base_link" xyz="-0.3 0 0.02" rpy="0 0.2 0" axis="0 0 3" spin="-1"
                k_thrust="0 0 1e-5" k_drag="0 0 1e-7" speed_max="900"/>
  <mavpin:motor joint="tilt_joint" resistance="2.0" torque_constant="0.05" voltage_max="12"/>
  <mavpin:wing name="left" link="wing_link" area="0.12" chord="0.2" span="0.6" rpy="0 0 0.1">
    <mavpin:analytic CL0="0.1" CD0="0.03" oswald="0.8"/>
  </mavpin:wing>
</robot>
'''


def write(tmp_path: Path, text: str, name: str = "vehicle.urdf") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path
