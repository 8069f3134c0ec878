"""Rotor wrenches, allocation matrix and hover (issue: vehicle description, items 5 and 6)."""
import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin.dynamics.pinocchio_dynamics import forward_dynamics, hybrid_dynamics, inverse_dynamics
from mavpin.simulation import state_with_rotor_speeds
from mavpin.wrenches import allocation_matrix, gravity_wrench_body, hover, rotor_external_forces

# Table 4.1 (thesis): d, k_l, k_d
D, KL, KD = 0.175, 3.8305e-6, 2.2518e-8


def test_phantom2_hover_speed_is_the_thesis_value():
    veh = mavpin.load_vehicle("phantom2")
    h = hover(veh)
    assert h.feasible, h.message
    np.testing.assert_allclose(h.speeds, 800.16, atol=0.01)
    assert h.rank == 4


def test_phantom2_allocation_is_restored_eq_3_3_29():
    veh = mavpin.load_vehicle("phantom2")
    K = np.array([
        [0, -D * KL, 0, D * KL],
        [D * KL, 0, -D * KL, 0],
        [KD, -KD, KD, -KD],
        [0, 0, 0, 0],
        [0, 0, 0, 0],
        [KL, KL, KL, KL],
    ])
    A = allocation_matrix(veh)
    assert A.shape == (6, 4)
    np.testing.assert_allclose(A, K, rtol=0, atol=1e-12 * np.abs(K).max())
    # relative check entry-wise on the non-zero pattern too
    nz = K != 0
    np.testing.assert_allclose(A[nz], K[nz], rtol=1e-12)


def test_allocation_is_the_same_in_every_rotor_mode():
    A = [allocation_matrix(mavpin.load_vehicle("phantom2", rotors=m)) for m in ("bodies", "lumped", "ignored")]
    np.testing.assert_allclose(A[0], A[1], atol=1e-15)
    np.testing.assert_allclose(A[0], A[2], atol=1e-15)


def _hoverable():
    out = []
    for name in mavpin.list_vehicles():
        veh = mavpin.load_vehicle(name)
        if hover(veh).feasible:
            out.append(name)
    return out


def _rest_state(veh, speeds):
    q, v, om = state_with_rotor_speeds(veh, speeds)
    return q, v, om


def test_most_bundled_vehicles_can_hover():
    names = _hoverable()
    for expected in ("phantom2", "quad_x", "hexarotor", "octorotor", "tiltrotor", "quad_fixed_wing",
                     "quad_tilt_wing", "quad_arm", "iris", "hector", "hextilt_flying_arm_5"):
        assert expected in names, f"{expected} cannot hover: {hover(mavpin.load_vehicle(expected)).message}"


@pytest.mark.parametrize("name", mavpin.list_vehicles())
def test_hover_solution_holds_the_vehicle_at_rest(name):
    veh = mavpin.load_vehicle(name)
    h = hover(veh)
    if not h.feasible:
        pytest.fail(f"{name}: bundled vehicle should hover: {h.message}")
    q, v, om = _rest_state(veh, h.speeds)
    # hybrid form: joints held (no joint acceleration) -> body acceleration zero
    a_b, tau_j = hybrid_dynamics(veh, q, v, np.zeros(veh.model.nv - 6), omega_inputs=om)
    np.testing.assert_allclose(a_b, 0.0, atol=1e-9)
    # ABA with the torques of the hybrid solution: everything stays at rest
    tau = np.concatenate([np.zeros(6), tau_j])
    a = forward_dynamics(veh, q, v, tau, omega_inputs=om)
    np.testing.assert_allclose(a, 0.0, atol=1e-9)


@pytest.mark.parametrize("name", mavpin.list_vehicles())
@pytest.mark.parametrize("rotors", ["bodies", "lumped"])
def test_aba_after_rnea_returns_the_accelerations(name, rotors):
    veh = mavpin.load_vehicle(name, rotors=rotors)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = pin.randomConfiguration(veh.model, -np.ones(veh.model.nq), np.ones(veh.model.nq))
        q[:3] = rng.normal(size=3)
        v = rng.normal(size=veh.model.nv)
        om = rng.uniform(300, 900, size=len(veh.input_rotors)) if veh.input_rotors else None
        a = rng.normal(size=veh.model.nv)
        tau = inverse_dynamics(veh, q, v, a, omega_inputs=om)
        # the free-flyer part of tau is the wrench a 'hand' would need; ABA gets it as torque
        a2 = forward_dynamics(veh, q, v, tau, omega_inputs=om)
        np.testing.assert_allclose(a2, a, rtol=1e-10, atol=1e-10 * (1 + np.abs(a).max()))
    # and at the hover solution, from rest (issue 2 acceptance): rotors at their hover speeds
    h = hover(veh)
    assert h.feasible, h.message
    q, v, om = _rest_state(veh, h.speeds)
    for a in (np.zeros(veh.model.nv), rng.normal(size=veh.model.nv)):
        tau = inverse_dynamics(veh, q, v, a, omega_inputs=om)
        a2 = forward_dynamics(veh, q, v, tau, omega_inputs=om)
        np.testing.assert_allclose(a2, a, rtol=0, atol=1e-10)


def test_rotor_forces_sum_to_the_allocation_wrench():
    """The external forces applied per joint, moved to {b}, equal A θ̇² (one test of the frames)."""
    veh = mavpin.load_vehicle("tiltrotor", rotors="lumped")
    rng = np.random.default_rng(3)
    q = veh.neutral()
    for j in veh.joints:
        q[j.idx_q] = rng.uniform(-0.5, 0.5)
    speeds = rng.uniform(200, 900, size=veh.n_rotors)
    from mavpin.simulate_outputs import body_wrench

    fext = rotor_external_forces(veh, speeds)
    np.testing.assert_allclose(body_wrench(veh, q, fext), allocation_matrix(veh, q) @ speeds**2, rtol=1e-12,
                               atol=1e-15)


def test_gravity_wrench_of_a_level_vehicle_is_weight_at_the_com():
    veh = mavpin.load_vehicle("quad_arm")
    F = gravity_wrench_body(veh)
    m = veh.mass
    np.testing.assert_allclose(F[3:], [0, 0, -9.81 * m], rtol=1e-12)
    data = veh.data()
    c = pin.centerOfMass(veh.model, data, veh.neutral())
    np.testing.assert_allclose(F[:3], np.cross(c, [0, 0, -9.81 * m]), atol=1e-12)


def test_rotor_speed_input_is_checked():
    veh = mavpin.load_vehicle("phantom2", rotors="lumped")
    with pytest.raises(ValueError, match="omega_inputs"):
        forward_dynamics(veh, veh.neutral(), np.zeros(veh.model.nv), np.zeros(veh.model.nv))
    with pytest.raises(ValueError, match=r"\(4,\)"):
        forward_dynamics(veh, veh.neutral(), np.zeros(6), np.zeros(6), omega_inputs=[1.0, 2.0])


def test_a_vehicle_that_cannot_hover_says_so(tmp_path):
    """Speed limits below the hover speed: hover is reported infeasible, not clipped silently."""
    src = mavpin.load_vehicle("phantom2").urdf_path.read_text()
    bad = src.replace('speed_max="1047.197"', 'speed_max="700"')
    assert bad != src
    p = tmp_path / "weak.urdf"
    p.write_text(bad)
    h = hover(mavpin.load_vehicle(p))
    assert not h.feasible
    assert "limits" in h.message


def test_tiltrotor_thrust_follows_the_tilt_angle():
    """Rotor 1 sits 0.02 m above its tilt axis (-x, through (-0.175, 0, 0)); tilt it by 30°.

    Hand computation: rotation by φ about -x maps z to (0, sin φ, cos φ); rotor 1 (axis -z,
    spin -1) thrusts along +z of its tilt link, so f = k_l (0, 1/2, √3/2); its centre is at
    p = (-0.175, 0.02 sin φ, 0.02 cos φ), so p × f = k_l (0, 0.175·√3/2, -0.175/2); the drag
    torque −k_d r with r = -(0, sin φ, cos φ) adds k_d (0, 1/2, √3/2).
    """
    veh = mavpin.load_vehicle("tiltrotor")
    q = veh.neutral()
    q[veh.joint("tilt1_joint").idx_q] = np.pi / 6
    A = allocation_matrix(veh, q)
    i = [r.name for r in veh.rotors].index("rotor1")
    s3 = np.sqrt(3) / 2
    expected = np.array([0.0, KL * 0.175 * s3 + KD * 0.5, -KL * 0.175 / 2 + KD * s3,
                         0.0, KL * 0.5, KL * s3])
    np.testing.assert_allclose(A[:, i], expected, rtol=1e-12, atol=1e-18)
    # the other rotors are untouched: thrust straight up
    for k in range(4):
        if k != i:
            np.testing.assert_allclose(A[3:, k], [0, 0, KL], atol=1e-18)
    # and the direction follows the angle over the whole range
    for phi in np.linspace(-np.pi / 2, np.pi / 2, 7):
        q[veh.joint("tilt1_joint").idx_q] = phi
        f = allocation_matrix(veh, q)[3:, i]
        np.testing.assert_allclose(f / KL, [0, np.sin(phi), np.cos(phi)], atol=1e-12)


def test_invalid_configuration_and_speeds_are_refused():
    """A non-unit quaternion or (cos, sin) pair, or a NaN rotor speed, is an error, not a silently
    scaled rotation or a NaN acceleration."""
    veh = mavpin.load_vehicle("phantom2")
    zero = np.zeros(veh.model.nv)
    q = veh.neutral()
    q[3:7] = [0.0, 0.0, 0.0, 2.0]
    with pytest.raises(ValueError, match=r"root_joint q\[3:7\] has norm 2; .*unit norm"):
        forward_dynamics(veh, q, zero, zero)
    q = veh.neutral()
    q[7] = 0.5  # rotor1's (cos, sin) = (0.5, 0)
    with pytest.raises(ValueError, match=r"rotor1_joint q\[7:9\] has norm 0.5"):
        inverse_dynamics(veh, q, zero, zero)
    q = veh.neutral()
    q[3:7] = [0.0, 0.0, 0.0, 1.0 + 1e-12]  # rounding drift is accepted
    forward_dynamics(veh, q, zero, zero)
    lumped = mavpin.load_vehicle("phantom2", rotors="lumped")
    with pytest.raises(ValueError, match=r"omega_inputs holds non-finite values \[800.0, 800.0, 800.0, nan\]"):
        forward_dynamics(lumped, lumped.neutral(), np.zeros(6), np.zeros(6),
                         omega_inputs=[800.0, 800.0, 800.0, np.nan])
