"""A lower bound for minimum-time flights: the point mass with the vehicle's largest thrust.

Whatever the attitude and the rotor speeds, the centre of mass of a multirotor whose rotors are
bounded by ``θ̇_max`` accelerates as ``p̈ = f/m + g`` with a thrust ``‖f‖ ≤ F_max = ‖Σ K_l r_i‖
θ̇_max²`` (all rotors at full speed, thrusts parallel: the largest total thrust). Every flight of
the vehicle between two hovers is therefore a flight of that point mass, and the point mass's
minimum time is a lower bound of the vehicle's.

:func:`point_mass_min_time` solves the point mass's problem (rest to rest, thrust within the
ball ``‖f‖ ≤ F_max``, free time) by multiple shooting with piecewise-constant thrust, integrated
exactly (``N`` intervals, IPOPT): its time approaches the continuous optimum from above as ``N``
grows. :func:`acceleration_bound` is the cruder closed form ``2 √(D / a_max)`` with
``a_max = F_max/m + g`` (rest to rest over a distance ``D`` at most ``a_max`` in any direction).
Positions in ``{s}`` [m], times [s], forces [N].
"""
from __future__ import annotations

import numpy as np


def max_thrust(plant) -> float:
    """``F_max`` [N]: the norm of the summed thrust vectors at every rotor's ``speed_max``."""
    K = np.asarray(plant.K, dtype=float)
    return float(np.linalg.norm(K[3:6] @ (np.asarray(plant.speed_max, dtype=float) ** 2)))


def acceleration_bound(plant, start, target) -> float:
    """``2 √(D / (F_max/m + ‖g‖))`` [s] (module docstring)."""
    D = float(np.linalg.norm(np.asarray(target, float) - np.asarray(start, float)))
    a = max_thrust(plant) / plant.mass + float(np.linalg.norm(plant.gravity_world))
    return 2.0 * np.sqrt(D / a)


def point_mass_min_time(plant, start, target, N: int = 400) -> dict:
    """The point mass's minimum time rest to rest (module docstring): ``{"time_s", "N",
    "success", "max_thrust_N"}``."""
    import casadi as ca

    m, g, F = float(plant.mass), np.asarray(plant.gravity_world, dtype=float), max_thrust(plant)
    p0, pf = np.asarray(start, dtype=float), np.asarray(target, dtype=float)
    opti = ca.Opti()
    T = opti.variable()
    P, V, U = opti.variable(3, N + 1), opti.variable(3, N + 1), opti.variable(3, N)
    h = T / N
    for k in range(N):
        a = U[:, k] * (F / m) + ca.DM(g)  # U: thrust / F_max, ‖U‖ ≤ 1
        opti.subject_to(P[:, k + 1] == P[:, k] + h * V[:, k] + 0.5 * h * h * a)
        opti.subject_to(V[:, k + 1] == V[:, k] + h * a)
        opti.subject_to(ca.sumsqr(U[:, k]) <= 1)
    opti.subject_to(P[:, 0] == p0)
    opti.subject_to(P[:, N] == pf)
    opti.subject_to(V[:, 0] == 0)
    opti.subject_to(V[:, N] == 0)
    opti.subject_to(T >= 1e-3)
    opti.minimize(T)
    guess = 2 * acceleration_bound(plant, p0, pf)
    opti.set_initial(T, guess)
    s = np.linspace(0, 1, N + 1)
    opti.set_initial(P, (p0[:, None] + (pf - p0)[:, None] * s[None, :]))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-10, "max_iter": 500})
    try:
        sol = opti.solve()
        return {"time_s": float(sol.value(T)), "N": N, "success": True, "max_thrust_N": F}
    except RuntimeError:
        return {"time_s": float(opti.debug.value(T)), "N": N, "success": False, "max_thrust_N": F}
