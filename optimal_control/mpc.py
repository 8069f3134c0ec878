"""Model-predictive control: receding-horizon re-planning with real-time iterations.

:class:`MPCController` is a controller for :func:`mavpin.control.closed_loop.run_closed_loop`
(``mavpin fly --controller mpc``; registered through the entry point ``mavpin.controllers``, so
mavpin's core does not import the planner). At every control instant it

1. reads the measured state (pose, twist, joint states; the rotor speeds of rotor bodies, else
   its own last command) from Pinocchio's ``(q, v)`` (:mod:`mavpin.state`, the one seam between
   the orderings);
2. updates the disturbance estimate ``a_d`` [m/s², in ``{s}``]: the difference between the
   measured world velocity and the one its last solution predicted for this instant, low-pass
   filtered (time constant :attr:`MPCSettings.disturbance_time_constant`). It absorbs a wrong mass,
   wind and gusts, and makes the control offset-free;
3. shifts the previous solution by the time elapsed (interpolated on the group) — the warm start;
4. runs :attr:`MPCSettings.iterations` Gauss–Newton SQP iterations (:class:`optimal_control.rti.RTI`:
   one is the real-time iteration) of the problem of :mod:`optimal_control.rti` on ``N`` intervals
   over :attr:`MPCSettings.horizon` seconds, tracking the reference (a plan, or a hover at a
   target) with the minimum-torque term of the planner's objective;
5. commands the rotor speeds the solution gives a motor time constant plus half a control period
   ahead (the rotor-body speed loops lag their command by about ``T_m``), within their limits,
   and — for tilt, wing and arm joints, driven by joint accelerations in the planner's model —
   the joint torques of the planned accelerations at the measured state (the hybrid dynamics of
   the model, compiled with the stage code).

The model is the planner's (:class:`~optimal_control.plant.Plant` of the nominal vehicle, wings
and body drag when the vehicle has them). When the vehicle has rotor bodies the model keeps their
spin (:meth:`~optimal_control.plant.Plant.with_rotor_spin`, :attr:`MPCSettings.rotor_spin`): the
gyroscopic and spin-up torques of the rotors on the body and on tilt joints, exact for rotors
symmetric about their axes (for others, e.g. two-blade propellers, the rotor's inertia is that of
its angle zero); the rotors are otherwise massless, their inertia lumped into their carriers. The
plant it flies may differ (a heavier vehicle, wind). Bounds: the rotor speeds are constraints of
every QP; joint positions and rates are held by the tracking terms only (the flight's limit check
reports a breach). The disturbance estimate is a force: a torque the model
misses leaves a slow offset.

Statistics (:meth:`MPCController.statistics`): solve times per control instant (median, 99th
percentile, max) [s], QP iterations, the share of instants whose speeds were at a bound.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from mavpin import lie
from mavpin.control.se3 import SPEED_HEADROOM, Command
from mavpin.spatial import motion_from_pin, motion_to_pin
from mavpin.state import quaternion_to_rotation

from .blas_threads import SingleBlasThread
from .boxqp import solve_box_qp
from .rti import RTI, Weights


@dataclass(frozen=True)
class MPCSettings:
    """``N`` intervals over ``horizon`` [s]; ``iterations`` SQP iterations per control instant
    (1: real-time iteration); the disturbance estimate's time constant [s] (``inf``: off); the
    motor time constant [s] the command leads by; the residual weights; ``compiled`` as for the
    planner (``False``: CasADi's interpreter); ``rotor_spin``: for a vehicle with rotor bodies,
    keep their spin in the model (``False``: massless rotors, as the planner's)."""

    N: int = 20
    horizon: float = 1.0
    iterations: int = 1
    disturbance_time_constant: float = 0.15
    motor_time_constant: float = 0.02
    weights: Weights = field(default_factory=Weights)
    integrator: str = "so3xr3-cayley-rk4"
    compiled: bool = True
    rotor_spin: bool = True

    def __post_init__(self):
        if int(self.N) != self.N or self.N < 2:
            raise ValueError(f"MPC N = {self.N!r}: an integer >= 2 (intervals of the horizon)")
        if not (np.isfinite(self.horizon) and self.horizon > 0):
            raise ValueError(f"MPC horizon = {self.horizon!r} s: a finite number > 0")
        if int(self.iterations) != self.iterations or self.iterations < 1:
            raise ValueError(f"MPC iterations = {self.iterations!r}: an integer >= 1 per control instant")
        for name in ("compiled", "rotor_spin"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"MPC {name} = {getattr(self, name)!r}: true or false")
        if not self.disturbance_time_constant > 0:
            raise ValueError(f"disturbance_time_constant = {self.disturbance_time_constant!r} s: > 0 (inf: no estimate)")


class _ReferenceGrid:
    """The reference's node states ``g = (vec R, p, V, z)`` at any times, from a fine grid."""

    def __init__(self, rti: RTI, reference, step: float = 1e-3):
        plant = rti.plant
        self.step = step
        w_hover = np.asarray(plant.hover_speeds(), float) / rti.speed_scale
        traj = getattr(reference, "trajectory", None)
        if traj is None:  # a fixed target: hover there, at rest
            p = np.asarray(reference(0.0).position, float)
            yaw = float(reference(0.0).yaw)
            g = np.zeros((1, rti.ng))
            g[0, 0:9] = lie.exp3(np.array([0.0, 0.0, yaw])).flatten(order="F")
            g[0, 9:12] = p
            g[0, 18 + 2 * rti.m:] = w_hover
            self.grid = g
            return
        T = traj.duration
        n = max(2, int(np.ceil(T / step)) + 1)
        ts = float(traj.t[0]) + np.linspace(0.0, T, n)
        s = traj.sample(ts)
        R = np.array([quaternion_to_rotation(x) for x in s.q[:, 3:7]])
        g = np.zeros((n, rti.ng))
        g[:, 0:9] = R.transpose(0, 2, 1).reshape(n, 9)  # column-major vec R
        g[:, 9:12] = s.q[:, 0:3]
        g[:, 12:18] = np.array([motion_from_pin(v[0:6]) for v in s.v])
        speeds = None
        if "rotor_speeds" in traj.inputs:
            names = list(traj.input_names["rotor_speeds"])
            if all(r in names for r in plant.rotor_names):
                fn = traj.input_function("rotor_speeds", float(traj.t[0]))
                cols = [names.index(r) for r in plant.rotor_names]
                speeds = np.array([np.asarray(fn(t - float(traj.t[0])))[cols] for t in ts])
        g[:, 18 + 2 * rti.m:] = w_hover if speeds is None else speeds / rti.speed_scale
        m = rti.m
        names = list(traj.joint_names)
        for k, j in enumerate(plant.joints):  # joints by name (missing ones: neutral, at rest)
            if j.name in names:
                i = names.index(j.name)
                iq = 7 + sum(traj.joint_nq[:i])
                g[:, 18 + k] = s.q[:, iq] if traj.joint_nq[i] == 1 else np.arctan2(s.q[:, iq + 1], s.q[:, iq])
                g[:, 18 + m + k] = s.v[:, 6 + i]
        # after the end: hover at the last pose and joint positions, at rest
        end = g[-1].copy()
        end[12:18] = 0.0
        end[18 + m:18 + 2 * m] = 0.0
        R_end = end[0:9].reshape(3, 3, order="F")
        try:
            end[18 + 2 * m:] = np.asarray(plant.hover_speeds(end[18:18 + m] if m else None, R_end), float) / rti.speed_scale
        except ValueError:  # no hover there (a wing-borne end): keep the last speeds
            pass
        self.grid = np.vstack([g, end[None, :]])

    def at(self, times) -> np.ndarray:
        idx = np.clip(np.rint(np.asarray(times) / self.step).astype(int), 0, len(self.grid) - 1)
        return self.grid[idx]


class MPCController:
    """The model-predictive controller of the module docstring, for ``vehicle`` (the nominal model)
    tracking ``reference`` (:class:`mavpin.control.reference.TrajectoryReference` or
    :class:`~mavpin.control.reference.FixedTarget`). Options: the fields of :class:`MPCSettings`."""

    name = "mpc"

    def __init__(self, vehicle, reference, settings: MPCSettings | None = None, **options):
        from mavpin import load_vehicle
        from mavpin.wrenches import rotor_speed_bounds

        from .plant import Plant, PlantError
        from .problem import make_objective

        self.settings = settings or MPCSettings(**options)
        st = self.settings
        lumped = vehicle if not vehicle.body_rotors else load_vehicle(str(vehicle.source), rotors="lumped",
                                                                    drag=vehicle.drag)
        plant = Plant.from_vehicle(lumped)
        if vehicle.body_rotors and st.rotor_spin:
            from mavpin.description.parameters import rotor_spin_inertias

            plant = plant.with_rotor_spin(rotor_spin_inertias(vehicle, strict=False))
        body = {j.name: j for j in vehicle.joints}
        m_ = vehicle.model
        missing = [j.name for j in plant.joints if j.name not in body]
        if missing:
            raise PlantError(f"vehicle {vehicle.name!r}: joints {missing} of its planning model are not in the "
                             "flown model")
        # measured joints (Pinocchio q, v of the flown vehicle) and the order of the command's torques
        self._joint_q = [(body[j.name].idx_q, body[j.name].nq) for j in plant.joints]
        self._joint_v = np.array([body[j.name].idx_v for j in plant.joints], dtype=int)
        others = [j.name for j in vehicle.joints if j.role != "rotor"]
        self._torque_order = np.array([plant.joint_names.index(name) for name in others], dtype=int) \
            if plant.joints else None
        self.vehicle, self.plant, self.reference = vehicle, plant, reference
        self.h = st.horizon / st.N
        self.rti = RTI(plant, make_objective("min_torque", plant), st.N, self.h, st.weights, st.integrator)
        self.code = self.rti.load(st.compiled)
        self.grid = _ReferenceGrid(self.rti, reference)
        n, N = plant.n_rotors, st.N
        self.sc = self.rti.speed_scale
        # bounds of the controls (scaled speeds at the next node; joint accelerations are free), the
        # top speed less the headroom the speed loops need (as the SE(3) controller's)
        mj = plant.n_joints
        lo = np.concatenate([np.asarray(plant.speed_min, float) / self.sc, np.full(mj, -np.inf)])
        hi = np.concatenate([np.asarray(plant.speed_max, float) * (1.0 - SPEED_HEADROOM) / self.sc, np.full(mj, np.inf)])
        self._lo_all, self._hi_all = np.tile(lo, N), np.tile(hi, N)
        # measured rotor speeds: rotor bodies' joint velocities (vehicle.rotors order = plant order)
        self._rotor_v = [None if r.joint_id is None else (m_.joints[r.joint_id].idx_v, float(r.direction))
                         for r in vehicle.rotors]
        self._wlo, self._whi = rotor_speed_bounds(vehicle)
        self._nodes = np.arange(N + 1)
        self._blas = SingleBlasThread()
        self.warm_up()

    def reset(self) -> None:
        """Forget the last solution, the disturbance estimate and the statistics (a new flight)."""
        n, N = self.plant.n_rotors, self.rti.N
        self.G = None
        self.U = None
        self.a_dist = np.zeros(3)
        self._pred = None
        self._last_t = None
        self._period = None
        self._last_cmd = None
        self._active = np.zeros(N * (n + self.plant.n_joints), np.int8)
        self.solve_times: list[float] = []
        self.qp_iterations: list[int] = []
        self.qp_unsettled = 0  # QPs stopped at their iteration limit (a feasible, not optimal, step)
        self.at_bound: list[bool] = []

    def warm_up(self) -> None:
        """Two control steps from the reference's first state, then :meth:`reset`: the first step
        of a flight then does not pay for first calls (buffers, caches)."""
        from mavpin.state import rotation_to_quaternion

        g = self.grid.at(np.zeros(1))[0]
        R = g[0:9].reshape(3, 3, order="F")
        q = np.concatenate([g[9:12], rotation_to_quaternion(R), np.zeros(self.vehicle.model.nq - 7)])
        v = np.concatenate([motion_to_pin(g[12:18]), np.zeros(self.vehicle.model.nv - 6)])
        for i, iv in enumerate(self._rotor_v):
            if iv is not None:
                v[iv[0]] = iv[1] * g[18 + 2 * self.plant.n_joints + i] * self.sc
        for k, (iq, nq) in enumerate(self._joint_q):
            if nq == 1:
                q[iq] = g[18 + k]
            else:
                q[iq:iq + 2] = np.cos(g[18 + k]), np.sin(g[18 + k])
        if self.plant.n_joints:
            v[self._joint_v] = g[18 + self.plant.n_joints:18 + 2 * self.plant.n_joints]
        self.reset()
        for k in range(2):
            self(0.005 * k, q, v)
        self.reset()

    # -- state --------------------------------------------------------------------------
    def measured(self, q, v, w_last):
        """``g`` of the measured state (module docstring, step 1)."""
        g = np.empty(self.rti.ng)
        R = quaternion_to_rotation(q[3:7])
        g[0:9] = R.flatten(order="F")
        g[9:12] = q[0:3]
        g[12:18] = motion_from_pin(v[0:6])
        w = np.array([w_last[i] if iv is None else iv[1] * v[iv[0]] for i, iv in enumerate(self._rotor_v)])
        mj = self.plant.n_joints
        for k, (iq, nq) in enumerate(self._joint_q):
            g[18 + k] = q[iq] if nq == 1 else np.arctan2(q[iq + 1], q[iq])
        if mj:
            g[18 + mj:18 + 2 * mj] = v[self._joint_v]
        g[18 + 2 * mj:] = w / self.sc
        return g, R

    def _shift(self, frac: float):
        """Advance the iterate by ``frac`` intervals: linear interpolation between nodes, the
        attitudes made orthogonal again by a Newton step of the polar decomposition,
        ``R ← ½ R (3 − RᵀR)`` (the chord between two attitudes a few degrees apart is a rotation
        to second order). Past the last node the last one is held."""
        if frac <= 0:
            return
        G, U = self.G, self.U
        N = self.rti.N
        whole = int(np.floor(frac))
        a = frac - whole
        idx = np.minimum(self._nodes + whole, N)
        idx1 = np.minimum(idx + 1, N)
        new = (1 - a) * G[idx] + a * G[idx1]
        X = new[:, 0:9].reshape(-1, 3, 3)  # Rᵀ of every node (vec R is column-major)
        new[:, 0:9] = (0.5 * X @ (3.0 * np.eye(3) - np.swapaxes(X, 1, 2) @ X)).reshape(-1, 9)
        self.G = new
        ju = np.minimum(self._nodes[:N] + whole, N - 1)
        ju1 = np.minimum(ju + 1, N - 1)
        self.U = (1 - a) * U[ju] + a * U[ju1]

    def _start(self, t, g):
        """The first iterate: the reference over the horizon from the measured state."""
        N = self.rti.N
        refs = self.grid.at(t + self.h * np.arange(N + 1))
        self.G = refs.copy()
        self.G[0] = g
        mj = self.plant.n_joints
        self.U = np.hstack([refs[1:, 18 + 2 * mj:], np.zeros((N, mj))])

    # -- control ------------------------------------------------------------------------
    def __call__(self, t: float, q, v):
        tic = time.perf_counter()
        with self._blas:
            cmd = self._step(t, q, v)
        self.solve_times.append(time.perf_counter() - tic)
        return cmd

    def _step(self, t: float, q, v):
        st, rti = self.settings, self.rti
        n, N = self.plant.n_rotors, rti.N
        w_last = self._last_cmd if self._last_cmd is not None else \
            self.grid.at(np.array([t]))[0, 18 + 2 * self.plant.n_joints:] * self.sc
        g, R = self.measured(np.asarray(q, float), np.asarray(v, float), w_last)
        if self.G is None:
            self._start(t, g)
        else:
            dt = t - self._last_t
            if dt > 0:
                self._period = dt
            if self._pred is not None and np.isfinite(st.disturbance_time_constant) and dt > 0:
                v_meas = R @ g[15:18]
                gain = min(1.0, dt / st.disturbance_time_constant)
                self.a_dist = self.a_dist + gain * (v_meas - self._pred) / dt
            self._shift(dt / self.h)
        self.G[0] = g
        refs = self.grid.at(t + self.h * np.arange(N + 1))
        its = 0
        for _ in range(st.iterations):
            lin = rti.linearise(self.G, self.U, t, self.a_dist, refs)
            H, gq, step = rti.condense(*lin)
            Uf = self.U.reshape(-1)
            lo = self._lo_all - Uf
            hi = self._hi_all - Uf
            res = solve_box_qp(H, gq, lo, hi, self._active)
            its += res.iterations
            self.qp_unsettled += not res.converged
            self._active = res.active
            dU = res.x
            dX = step(dU)
            self._retract(dX)
            self.U = self.U + dU.reshape(N, -1)
        # the command: the planned speed T_m + T_c/2 ahead (module docstring, step 5); the control
        # period is the last interval between calls (before the second call: 5 ms, 200 Hz)
        period = self._period or 0.005
        lead = st.motor_time_constant + 0.5 * period
        mj = self.plant.n_joints
        w0 = self.G[0, 18 + 2 * mj:18 + 2 * mj + n]
        w_cmd = w0 + (self.U[0, 0:n] - w0) * min(lead / self.h, 1.0)
        speeds = np.clip(w_cmd * self.sc, self._wlo, self._whi)
        # prediction of the world velocity at the next instant, for the disturbance estimate
        a = min(period / self.h, 1.0)
        V0, V1 = self.G[0, 12:18], self.G[1, 12:18]
        R1 = self.G[1, 0:9].reshape(3, 3, order="F")
        v0w, v1w = R @ V0[3:6], R1 @ V1[3:6]
        self._pred = (1 - a) * v0w + a * v1w
        self._last_t = t
        self._last_cmd = speeds
        sat = bool(np.any(self._active != 0))
        self.qp_iterations.append(its)
        self.at_bound.append(sat)
        torques = None
        if mj:  # the torques that give the planned joint accelerations at the measured state
            torques = rti.joint_torques(self.G[0], self.U[0], t)[self._torque_order]
        return Command(speeds, torques, sat)

    def _retract(self, dX):
        """Full step on the group at nodes 1..N (node 0 is the measurement)."""
        G = self.G
        R = G[1:, 0:9].reshape(-1, 3, 3).transpose(0, 2, 1) @ lie.cayley3_batch(dX[1:, 0:3])
        G[1:, 0:9] = R.transpose(0, 2, 1).reshape(-1, 9)
        G[1:, 9:12] += dX[1:, 3:6]
        G[1:, 12:] += dX[1:, 6:]

    def statistics(self) -> dict:
        """Solve times per control instant [s] (median, 99th percentile, max), QP iterations and
        the QPs stopped at their iteration limit, share of instants with a speed at its bound,
        the code that ran."""
        t = np.asarray(self.solve_times)
        if t.size == 0:
            return {"solves": 0}
        return {"solves": int(t.size), "solve_time_median_s": float(np.median(t)),
                "solve_time_p99_s": float(np.percentile(t, 99)), "solve_time_max_s": float(t.max()),
                "qp_iterations_median": float(np.median(self.qp_iterations)),
                "qp_unsettled": int(self.qp_unsettled),
                "at_bound_fraction": float(np.mean(self.at_bound)), "N": self.rti.N,
                "horizon_s": self.settings.horizon, "iterations": self.settings.iterations, "code": self.code}


def mpc_controller(vehicle, reference, **options) -> MPCController:
    """Factory of the controller registry (``mavpin.controllers`` entry point ``mpc``)."""
    return MPCController(vehicle, reference, **options)


__all__ = ["MPCController", "MPCSettings", "mpc_controller"]
