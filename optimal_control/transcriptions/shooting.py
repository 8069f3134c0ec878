"""Multiple shooting on a Lie group of poses with Runge–Kutta–Munthe-Kaas steps.

Decision variables (stage-wise, ``x = (x_0, u_0, x_1, u_1, …, x_N)``, the layout fatrop needs):

* state ``x_k = (ξ_k, V_k, θ_k, θ̇_k, w_k)``: the pose in local coordinates ``ξ_k = (r_k, s_k)``
  about a chart centre ``T̄_k`` (a tangent-space chart, below), the body twist ``V_k = (ω, v)``
  in ``{b}``, the positions and rates of the plant's actuated joints (tilt, wing, arm; absent
  for a rigid vehicle) and the scaled rotor speeds ``w_k = θ̇_rotor / θ̇_hover``;
* control ``u_k = (ẇ, τ̂)`` on ``[t_k, t_{k+1}]``: rotor speeds are **piecewise linear** in time
  (continuous, their bounds hold on the whole horizon because they hold at the nodes); joint
  torques ``τ = τ_scale τ̂`` (``τ_scale`` the URDF effort limit) are piecewise constant.

The dynamics are the plant's (:meth:`optimal_control.plant.Plant.accelerations`): the closed-form
recursive tree dynamics with rotor, wing and body-drag wrenches and wind, or, for a rigid
vehicle, thesis eq. 4.1.5 with the constant ``G_b⁻¹``.

The chart centres ``T̄_k`` are the poses of the initial guess (parameters of the NLP); since
``T̄_0 = T_0`` and ``T̄_N = T_f``, the pose boundary conditions are ``ξ_0 = ξ_N = 0``: the
initial state is fixed by simple bounds, the terminal state by equality rows ``x_N = x_f``
(see :mod:`optimal_control.stagewise`).

One interval (gap constraint ``x_{k+1} = F(x_k, u_k)``) integrates ``Ṫ = T [V]``,
``(V̇, θ̈) = f(T, V, θ, θ̇, θ̇_rotor, τ, t)`` (thesis eq. 4.1.5–6, 3.1.12) with ``steps`` explicit Runge–Kutta–Munthe-Kaas
steps (the Runge–Kutta tableau applied in the Lie algebra). Integrators (``integrator=``,
:data:`INTEGRATORS`):

``"so3xr3-cayley-rk5"`` (default; one step per interval)
    The pose group ``SO(3) × R³``: ``R = R̄ cay(r)``, ``p = p̄ + s`` (world frame), with the
    Cayley map :func:`mavpin.lie.cayley3` as the coordinate map of the steps and of the chart.
    Stage attitudes ``R_k cay(Θ_i)``, ``Θ̇ = dcay⁻¹_Θ(ω)`` (:func:`mavpin.lie.dcayley3_inv`,
    exact, so the scheme has the order of its tableau), positions ``ṗ = R v``, and
    ``r_{k+1} = cay⁻¹(R̄_{k+1}ᵀ R_{k+1})``. Tableau: Butcher's six-stage method of order 5
    (:data:`BUTCHER_RK5`). Everything is rational: no trigonometry and no series branches.
``"so3xr3-cayley-rk4"`` (two steps per interval)
    The same with the classical RK4 tableau.
``"se3-exp-rk4"`` (two steps per interval)
    The thesis's group ``SE(3)`` and its exponential: ``T = T̄ exp([ξ])`` (``ξ = (r, s)``,
    thesis §2.3), stage poses ``T_k exp([Ω_i])``, increments ``dexp⁻¹_{−Ω}(V) ≈ V + ½[ad_Ω]V
    + (1/12)[ad_Ω]²V`` (the next term of the series is of order 4, so the scheme is of order 4),
    ``T_{k+1} = T_k exp([Ω])`` and ``ξ_{k+1} = log(T̄_{k+1}⁻¹ T_{k+1})``.

All describe the same continuous dynamics; their plans differ by the integration error, which
the independent replay (:mod:`optimal_control.replay`) measures. On the thesis's 12 cases at
N = 50 the replays end within 8.7e−6 m (cayley-rk5, one step), 1.6e−4 m (either rk4, two steps)
and 2.6e−3 m (rk4, one step) of the target. The exact stage Hessians of cayley-rk5 (1 step),
cayley-rk4 and se3-exp-rk4 (2 steps) are 59 k, 84 k and 156 k SX instructions.

The running cost is integrated exactly for polynomial integrands up to degree 5 in time
(3-point Gauss–Legendre on each interval), which covers ``θ̇⁴`` objectives on linear speeds.
"""
from __future__ import annotations

import inspect
import re

import casadi as ca
import numpy as np

from mavpin import lie
from mavpin.integrate import BUTCHER_RK5, RK4

from ..guess import Guess
from ..problem import TWIST_COMPONENTS, OCProblem
from ..compiled import CompilerUnavailable, code_key, compile_object, default_flags, link_library
from ..stagewise import default_threads, oracle_functions, stage_functions
from .base import GL3_NODES, GL3_WEIGHTS, NLP, Transcription, Unpacked, _loose_components

_STAGE_KEYS = ("step", "jac", "cost", "lag", "lagp", "path")
_NP = 25  # stage parameters (9 + 9 + 3 + 1 + 3), see the integrators' step methods
N_REF = 50  # intervals at which the solver's objective is J/J_hover (see objective_rate)
JOINT_LIMIT_FRACTIONS = tuple(k / 8 for k in range(1, 8))
"""Where in each interval the position limits of servo-driven joints are path constraints (the
nodes are bounded by the state bounds). Between two samples ``h/8`` apart a parabola of curvature
``θ̈`` passes a bound by at most ``|θ̈| h² / 512``: 8e−4 rad for the 16 rad/s² of a tilt-wing
transition at h = 0.16 s, below the replay's 1e−3 rad. Bounding the nodes only let a wing pass its
limit by 2.6 mrad between them, at h/4, h/2, 3h/4 still by 3.3 mrad."""
INTEGRATORS = ("so3xr3-cayley-rk5", "so3xr3-cayley-rk4", "se3-exp-rk4")
DEFAULT_STEPS = {"so3xr3-cayley-rk5": 1, "so3xr3-cayley-rk4": 2, "se3-exp-rk4": 2}
"""Steps per interval when none is given: the replays of the thesis cases end within 1e−3 m."""


def _combine(coeffs, ks, h):
    """``h Σ_j coeffs_j k_j`` over the nonzero coefficients (a row of a Runge–Kutta tableau)."""
    return sum((h * c) * k for c, k in zip(coeffs, ks) if c != 0.0)


class MultipleShooting(Transcription):
    """Lie-group multiple shooting (see module docstring).

    Path constraints (:meth:`_path_function`) are built for IPOPT only; with fatrop the joint
    efforts and motor limits are checked by the replay instead (``motor_limits=False`` leaves the
    motor limits to the replay with IPOPT too, as for the thesis's Table 4.1, which has no motors).

    ``steps`` RKMK steps per interval of ``integrator`` (:data:`INTEGRATORS`, default the first;
    steps default :data:`DEFAULT_STEPS`). ``solver`` (``"ipopt"`` or ``"fatrop"``) selects the
    oracle layout. ``threads`` (default :func:`optimal_control.stagewise.default_threads`) threads
    evaluate the stage Jacobians and Hessians. ``compiled`` (default) compiles the per-stage functions to C once (cached on
    disk, flags ``compiler_flags``, default :func:`optimal_control.compiled.default_flags`) and
    links the N-specific NLP oracle into a library the solver is created from
    (:mod:`optimal_control.stagewise`, :mod:`optimal_control.compiled`); otherwise IPOPT gets
    the same block-wise exact derivatives as interpreted functions, and fatrop one expanded SX
    NLP (its CasADi interface takes no custom derivative functions).
    """

    name = "shooting"
    speed_interpolation = "linear"

    def __init__(self, plant, N, objective, steps: int | None = None, compiled: bool = True,
                 solver: str = "ipopt", compiler_flags=None, integrator: str | None = None,
                 motor_limits: bool = True, threads: int | None = None, scene=None,
                 time_weight: float | None = None):
        integrator = INTEGRATORS[0] if integrator is None else integrator
        self.scene = scene
        # free final time: the time scale σ = T / tf_guess is the last state (zero dynamics), the
        # intervals are σ h, and the cost adds time_weight · J_hover-rate · T (module docstring)
        self.time_weight = None if time_weight is None else float(time_weight)
        if self.time_weight is not None:
            if not (np.isfinite(self.time_weight) and self.time_weight >= 0):
                raise ValueError(f"time_weight must be finite and >= 0, got {time_weight!r}")
            if solver != "ipopt":
                raise ValueError(f"a free final time needs solver 'ipopt' (its time scale is a free terminal "
                                 f"state; {solver!r} fixes the terminal state by equality rows)")
        if scene is not None:
            if solver != "ipopt":
                raise ValueError(f"a scene needs path constraints: solver 'ipopt' (solver {solver!r} takes "
                                 "no inequality rows at the stages)")
            if integrator == "se3-exp-rk4":
                raise ValueError("a scene needs an SO(3) × R³ integrator (positions are chart offsets there); "
                                 "choose so3xr3-cayley-rk5")
            from ..vehicle_bounds import vehicle_radius

            self.vehicle_radius = vehicle_radius(plant, scene)
            self.clearance = self.vehicle_radius + scene.margin
        self.threads = default_threads() if threads is None else int(threads)
        if self.threads < 1:
            raise ValueError(f"threads must be at least 1, got {threads!r}")
        if integrator not in INTEGRATORS:
            raise ValueError(f"unknown integrator {integrator!r}; choose one of {list(INTEGRATORS)}")
        self.integrator = integrator
        self.steps = DEFAULT_STEPS[integrator] if steps is None else int(steps)
        if self.steps < 1:
            raise ValueError(f"steps per interval must be at least 1, got {steps!r}")
        # True, False, "background" (compiled if cached, else interpreted while a detached process
        # compiles it for later plans: optimal_control.compiled.CompilePending) or "cached"
        # (compiled if cached, else interpreted)
        self.compiled = compiled if compiled in ("background", "cached") else bool(compiled)
        self.solver = solver
        self.compiler_flags = compiler_flags
        self.compile_status = "interpreted"
        self.motor_limits = bool(motor_limits) and solver == "ipopt"
        self.m = plant.n_joints
        self.nz = 2 * self.m + plant.n_rotors  # (θ, θ̇, w)
        self.nx = 12 + self.nz + (self.time_weight is not None)  # (ξ, V, z[, σ])
        self.nu = plant.n_rotors + self.m  # (ẇ, τ̂)
        from ..problem import JOINT_ACCELERATION_REFERENCE

        self.acceleration_control = plant.actuation in ("acceleration", "servo")  # controls θ̈
        self.tau_scale = np.array([JOINT_ACCELERATION_REFERENCE if self.acceleration_control else
                                   (j.effort if np.isfinite(j.effort) and j.effort > 0 else 1.0)
                                   for j in plant.joints], dtype=float)  # joint controls u = input / scale
        super().__init__(plant, N, objective)

    @property
    def acceleration_weight(self) -> float:
        """``ε`` of the servo joints' ``ε Σ θ̈²`` (:func:`~optimal_control.problem.joint_acceleration_weight`)."""
        from ..problem import joint_acceleration_weight

        return joint_acceleration_weight(self.hover_rate)

    @property
    def objective_rate(self) -> float:
        """The NLP's objective is ``J / (objective_rate · tf) = (J / J_hover) · N / N_REF``.

        The hover-normalised cost, scaled with ``N`` so that its gradient per decision variable
        (``∝ h`` for a cost integrated over intervals ``h = tf/N``), the multipliers and the dual
        infeasibility that the solver's tolerance applies to keep their size as the intervals
        shorten. At the thesis's ``N = N_REF = 50`` it is ``J / J_hover``. Measured on the 12
        thesis cases with fatrop at N = 400: 201 iterations in all instead of 231.
        """
        return self.hover_rate * N_REF / self.N

    # -- symbolic ------------------------------------------------------------------------
    def split_z(self, z):
        """``(θ, θ̇, w)`` of the non-pose part ``z`` of a state."""
        m, n = self.m, self.n
        return z[0:m], z[m:2 * m], z[2 * m:2 * m + n]

    def rates(self, R, p, V, z, u, t):
        """``(V̇, ż, L_j)`` at attitude ``R``, position ``p`` (world, m), twist ``V``,
        ``z = (θ, θ̇, w)``, control ``u = (ẇ, û)`` and time ``t`` [s] (SX): the plant's dynamics
        (module docstring) and the joints' running cost ``L_j`` (0 without joints).

        Joint inputs ``û``: accelerations ``θ̈ = scale · û`` (hybrid dynamics, the torques follow)
        or torques ``τ = scale · û`` (forward dynamics), by ``plant.actuation``.
        Rigid plant (thesis eq. 4.1.5): ``ẇ`` is the rotor-speed rate itself, ``z = w``. A plant
        whose rotors keep their spin (:meth:`~optimal_control.plant.Plant.with_rotor_spin`) gets
        the rotor accelerations ``ẇ`` (scaled) for their spin-up torques.
        """
        theta, theta_dot, w = self.split_z(z)
        wdot = u[0:self.n]
        speeds = self.speed_scale * w
        spin = {"rotor_accelerations": self.speed_scale * wdot} if self.plant.spinning_rotors else {}
        if self.plant.rigid:
            if spin:
                spin["speeds"] = speeds
            return self.plant.body_acceleration(R, V, speeds * speeds, **spin), wdot, 0
        uj = ca.DM(self.tau_scale) * u[self.n:self.n + self.m] if self.m else ca.DM.zeros(0)
        if self.acceleration_control and self.m:
            qdd = uj
            Vd, tau = self.plant.hybrid(R, V, theta, theta_dot, speeds, qdd, p_sb=p, t=t, **spin)
            Lj = self.objective.joint_cost(tau, theta_dot, self.plant, qdd, self.acceleration_weight)
        else:
            Vd, qdd = self.plant.accelerations(R, V, theta, theta_dot, speeds, uj, p_sb=p, t=t, **spin)
            Lj = self.objective.joint_cost(uj, theta_dot, self.plant) if self.m else 0
        return Vd, ca.vertcat(theta_dot, qdd, wdot), Lj

    def stage_rates(self, R, p, V, z, u, t):
        """:meth:`rates` inside an integrator step: for a plant with joints or aerodynamics
        through one SX function of the rates built once (``_rates_fn``) and called at every
        stage, so that the tree recursion is traced in Python once per transcription instead of
        once per Runge–Kutta stage (the expression graph is the same, inlined by CasADi); the
        rigid plant's short body dynamics are written directly."""
        if self.plant.rigid:
            return self.rates(R, p, V, z, u, t)
        if getattr(self, "_rates_fn", None) is None:
            Rs, ps, Vs = ca.SX.sym("R", 3, 3), ca.SX.sym("p", 3), ca.SX.sym("V", 6)
            zs, us, ts = ca.SX.sym("z", self.nz), ca.SX.sym("u", self.nu), ca.SX.sym("t")
            a, zd, Lj = self.rates(Rs, ps, Vs, zs, us, ts)
            self._rates_fn = ca.Function("rates", [Rs, ps, Vs, zs, us, ts], [a, zd, ca.SX(Lj)])
        return self._rates_fn(R, p, V, z, u, t)

    def stage_cost(self, z, u, h):
        """Rotor running cost over one interval: exact for degree ≤ 5 in time on the linear
        speeds (the joints' cost is integrated with the step's own tableau, see the steps)."""
        theta, theta_dot, w = self.split_z(z)
        wdot = u[0:self.n]
        L = 0
        for tau_, wt in zip(GL3_NODES, GL3_WEIGHTS):
            L = L + wt * self.running_cost(w + (tau_ * h) * wdot)
        return h * L

    def time_scaled(self, x, pk, h):
        """``(pk, h)`` of a stage with a free final time: the interval ``σ h`` and the node time
        ``σ t_k`` (``σ`` the last state); unchanged for a fixed time."""
        if self.time_weight is None:
            return pk, h
        sig = x[self.nx - 1]
        return ca.vertcat(pk[0:21], sig * pk[21], pk[22:_NP]), sig * h

    def _stage_function(self) -> ca.Function:
        nz, nu = self.nz, self.nu
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", nu)
        pk0 = ca.SX.sym("pk", _NP)
        h0 = ca.SX.sym("h")
        pk, h = self.time_scaled(x, pk0, h0)
        step = self._step_se3_exp if self.integrator == "se3-exp-rk4" else self._step_so3xr3_cayley
        xi_next, V, z, Qj = step(x[0:6], x[6:12], x[12:12 + nz], u, pk, h / self.steps)
        cost = self.stage_cost(x[12:12 + nz], u, h) + Qj
        if self.time_weight is None:
            x_next = ca.vertcat(xi_next, V, z)
        else:
            x_next = ca.vertcat(xi_next, V, z, x[self.nx - 1])
            cost = cost + (self.time_weight * self.hover_rate) * h
        return ca.Function("shooting_stage", [x, u, pk0, h0], [x_next, cost],
                           ["x", "u", "p", "h"], ["x_next", "cost"])

    def _step_se3_exp(self, xi, V, z, u, pk, hs):
        """``steps`` RKMK4 steps on SE(3) with exp/log (module docstring). Stage parameters
        ``pk``: ``R̄_k`` (9, column-major), rotation (9) and translation (3) of ``T̄_{k+1}⁻¹ T̄_k``,
        ``t_k`` (1), ``p̄_k`` (3)."""
        Rbar = ca.reshape(pk[0:9], 3, 3)
        dR = ca.reshape(pk[9:18], 3, 3)
        dT = ca.vertcat(ca.horzcat(dR, pk[18:21]), ca.DM([[0, 0, 0, 1]]))
        Tbar = ca.vertcat(ca.horzcat(Rbar, pk[22:25]), ca.DM([[0, 0, 0, 1]]))
        A, b = RK4.A, RK4.b
        cs = [sum(row) for row in A]
        T = lie.exp6(xi)
        t0 = pk[21]
        Q = 0
        for j in range(self.steps):
            R0 = Rbar @ T[0:3, 0:3]
            Ks, As, Zs = [], [], []
            for i, row in enumerate(A):
                if i == 0:
                    Ri, Vi, zi = R0, V, z
                else:
                    Om = _combine(row, Ks, hs)
                    Ri, Vi, zi = R0 @ lie.exp3(Om[0:3]), V + _combine(row, As, hs), z + _combine(row, Zs, hs)
                # stage position (only for wind fields): T̄ T exp(Ω)
                pi = None if self.plant.rigid else (Tbar @ (T if i == 0 else T @ lie.exp6(Om)))[0:3, 3]
                a, zd, Lj = self.stage_rates(Ri, pi, Vi, zi, u, t0 + (j + cs[i]) * hs)
                As.append(a)
                Zs.append(zd)
                Q = Q + (b[i] * hs) * Lj
                Ks.append(Vi if i == 0 else lie.dexp_inv_series(Om, Vi, order=2))
            T = T @ lie.exp6(_combine(b, Ks, hs))
            V = V + _combine(b, As, hs)
            z = z + _combine(b, Zs, hs)
        return lie.log6(dT @ T), V, z, Q

    def _step_so3xr3_cayley(self, xi, V, z, u, pk, hs):
        """``steps`` RKMK steps on SO(3) × R³ with the Cayley map and the integrator's tableau
        (module docstring). Stage parameters ``pk``: ``R̄_k`` (9, column-major), ``R̄_{k+1}ᵀ R̄_k``
        (9), ``p̄_k − p̄_{k+1}`` (3), ``t_k`` (1), ``p̄_k`` (3)."""
        tableau = BUTCHER_RK5 if self.integrator == "so3xr3-cayley-rk5" else RK4
        A, b = tableau.A, tableau.b
        cs = [sum(row) for row in A]
        Rbar = ca.reshape(pk[0:9], 3, 3)
        dR = ca.reshape(pk[9:18], 3, 3)
        t0, pbar = pk[21], pk[22:25]
        Rl, s = lie.cayley3(xi[0:3]), xi[3:6]  # R = R̄_k Rl, p = p̄_k + s
        Q = 0  # the joints' running cost, by the same tableau
        for j in range(self.steps):
            R0 = Rbar @ Rl
            Ks, As, Zs, Ps = [], [], [], []
            for i, row in enumerate(A):
                if i == 0:
                    Ri, Vi, zi, si = R0, V, z, s
                else:
                    Th = _combine(row, Ks, hs)
                    Ri, Vi, zi = R0 @ lie.cayley3(Th), V + _combine(row, As, hs), z + _combine(row, Zs, hs)
                    si = s + _combine(row, Ps, hs)
                pi = None if self.plant.rigid else pbar + si
                a, zd, Lj = self.stage_rates(Ri, pi, Vi, zi, u, t0 + (j + cs[i]) * hs)
                As.append(a)
                Zs.append(zd)
                Q = Q + (b[i] * hs) * Lj
                Ps.append(Ri @ Vi[3:6])
                Ks.append(Vi[0:3] if i == 0 else lie.dcayley3_inv(Th, Vi[0:3]))
            Rl = Rl @ lie.cayley3(_combine(b, Ks, hs))
            s = s + _combine(b, Ps, hs)
            V = V + _combine(b, As, hs)
            z = z + _combine(b, Zs, hs)
        return ca.vertcat(lie.cayley3_inv(dR @ Rl), s + pk[18:21]), V, z, Q

    def _build(self) -> NLP:
        nx, nu = self.nx, self.nu
        F = self._stage_function()
        self.stage = F
        tag = {"so3xr3-cayley-rk5": "cay5", "so3xr3-cayley-rk4": "cay4", "se3-exp-rk4": "se3"}[self.integrator]
        label = "ms{}{}_{}".format(self.steps, tag, re.sub(r"\W", "_", self.plant.name))
        if self.scene is not None:  # the scene's rows are part of the stage code
            label += f"_scene{self.scene.digest}"
        if self.time_weight is not None:
            label += "_freetime"
        C, self.path_rows = self._path_function() if self.solver == "ipopt" else (None, [])
        fns = []

        def functions():  # the stage functions (exact AD on SX: seconds for a large plant), once
            if not fns:
                fns.extend(stage_functions(F, nx, nu, label, C))
            return fns

        # -O1 whatever the size: on the tiltrotor's 0.7 M-instruction stage Hessian, code built with
        # -O0 runs only 1.4x as fast as CasADi's interpreter, with -O1 13x (measured side by side)
        flags = tuple(default_flags() if self.compiler_flags is None else self.compiler_flags)
        if self.compiled:
            try:
                # the key of the code, from the step and path functions it is derived from: a cached
                # object is found without deriving and generating ~1e6 instructions first
                key = code_key([F.serialize(), "" if C is None else C.serialize(), nx, nu, label,
                                inspect.getsource(stage_functions)], flags)
                obj, ext = compile_object(functions, label, flags,
                                          background={"background": True, "cached": None}.get(self.compiled, False),
                                          key=key, names=[f"{label}_{k}" for k in _STAGE_KEYS])
                stage = {k: ext[f"{label}_{k}"] for k in _STAGE_KEYS}
                a = oracle_functions(stage, self.N, nx, nu, _NP, self.objective_rate, self.solver,
                                     threads=self.threads)
                lib = link_library(list(a.functions.values()), f"{label}_{self.solver}_N{self.N}", [obj])
                self.compile_status = f"compiled ({' '.join(self.compiler_flags or default_flags())}): {lib.name}"
                return NLP(x=a.x, p=a.p, f=a.f, g=a.g, lbg=a.lbg, ubg=a.ubg, J=a.J, equality=a.equality,
                           stagewise=True, library=str(lib))
            except CompilerUnavailable as exc:
                self.compile_status = f"interpreted ({exc})"
        if self.solver == "fatrop":
            return self._build_sx(F)
        a = oracle_functions(dict(zip(_STAGE_KEYS, functions())), self.N, nx, nu, _NP, self.objective_rate, "ipopt",
                             threads=self.threads)
        return NLP(x=a.x, p=a.p, f=a.f, g=a.g, lbg=a.lbg, ubg=a.ubg, J=a.J, equality=a.equality,
                   stagewise=True, options=a.ipopt_options())

    def node_state(self, x, pk):
        """``(R_sb, p_sb, V_b, θ, θ̇, speeds)`` of a node's state ``x`` with stage parameters ``pk``
        (SX; SO(3) × R³ chart: ``R = R̄ cay(r)``, ``p = p̄ + s``; SE(3): ``T̄ exp(ξ)``)."""
        Rbar, pbar = ca.reshape(pk[0:9], 3, 3), pk[22:25]
        if self.integrator == "se3-exp-rk4":
            T = lie.exp6(x[0:6])
            R, p = Rbar @ T[0:3, 0:3], pbar + Rbar @ T[0:3, 3]
        else:
            R, p = Rbar @ lie.cayley3(x[0:3]), pbar + x[3:6]
        theta, theta_dot, w = self.split_z(x[12:12 + self.nz])
        return R, p, x[6:12], theta, theta_dot, self.speed_scale * w

    def _path_function(self):
        """Path constraints at the nodes ``k = 0 … N−1`` (with the interval's control):
        ``(C(x, u, p, h) -> c, rows)`` with rows ``(label, lower, upper, kind)``, or ``(None, [])``.

        * servo-driven joints with a finite effort: the hybrid torque ``τ_j`` within ``±effort``;
        * servo-driven joints with position limits: the position within them at the fractions
          :data:`JOINT_LIMIT_FRACTIONS` of the interval (exact: the position is a parabola there);
        * first-order servos (``plant.actuation == "servo"``, kind ``"command"``): the command
          ``θ_c = θ + T_s θ̇`` within ``[command_lower, command_upper]`` at the start, the fractions
          :data:`JOINT_LIMIT_FRACTIONS` and the end of the interval (rows linear in ``x`` and ``u``);
        * motors with ``voltage_max`` / ``current_max`` (rotors: their drag torque at the node,
          ``κ θ̇²`` or the airflow-dependent one of a momentum/table rotor,
          :meth:`Plant.rotor_torques_at`; joints: their torque): ``|u| ≤ u_max``, ``|i| ≤ i_max``
          (thesis eq. 3.1.22);
        * wings (kind ``"stall"``, active when the problem asks, else unbounded): with the air
          velocity ``(u, v, w)`` in ``{wα'}`` and ``α = atan2(−w, u)``,
          ``−w − tan(α_s) u ≤ v_free`` and ``w − tan(α_s) u ≤ v_free`` [m/s] (``α ∈ [−α_s, α_s]``
          for ``u > 0`` once the stalling component exceeds ``v_free =
          problem.stall_free_speed``; smooth at zero airspeed).
        """
        from mavpin.motor import motor_current, motor_voltage

        plant = self.plant
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        pk0 = ca.SX.sym("pk", _NP)
        h0 = ca.SX.sym("h")
        pk, h = self.time_scaled(x, pk0, h0)
        R, p, V, theta, theta_dot, speeds = self.node_state(x, pk)
        c, rows = [], []
        tau = None
        if self.m:
            uj = ca.DM(self.tau_scale) * u[self.n:]
            if self.acceleration_control:
                _, tau = plant.hybrid(R, V, theta, theta_dot, speeds, uj, p_sb=p, t=pk[21])
                for k, j in enumerate(plant.joints):
                    if np.isfinite(j.effort) and j.effort > 0:
                        c.append(tau[k])
                        rows.append((f"effort of joint {j.name!r} [N·m]", -j.effort, j.effort, "effort"))
                # between the nodes a servo joint moves on the parabola θ + θ̇ τ + ½ θ̈ τ² (θ̈
                # constant on the interval): its limits at τ = h/8, …, 7h/8 (the nodes are bounded)
                for k, j in enumerate(plant.joints):
                    if np.isfinite(j.lower) or np.isfinite(j.upper):
                        for f in JOINT_LIMIT_FRACTIONS:
                            c.append(theta[k] + theta_dot[k] * (f * h) + 0.5 * uj[k] * (f * h) ** 2)
                            rows.append((f"position of joint {j.name!r} at {f:g} of the interval",
                                         j.lower, j.upper, "joint"))
                # servos: the command θ_c = θ + T_s θ̇ (a parabola on the interval too) within its
                # range at τ = 0, h/8, …, h (τ = h is the next node; the last node has no interval)
                for k, j in enumerate(plant.joints if plant.actuation == "servo" else ()):
                    sv = j.servo
                    if np.isfinite(sv.command_lower) or np.isfinite(sv.command_upper):
                        for f in (0.0, *JOINT_LIMIT_FRACTIONS, 1.0):
                            tq = f * h
                            c.append(theta[k] + theta_dot[k] * tq + 0.5 * uj[k] * tq ** 2
                                     + sv.time_constant * (theta_dot[k] + uj[k] * tq))
                            rows.append((f"servo command of joint {j.name!r} at {f:g} of the interval",
                                         sv.command_lower, sv.command_upper, "command"))
            else:
                tau = uj
        motors = []
        if self.motor_limits and any(m is not None for m in plant.motors):
            rotor_torque = plant.rotor_torques_at(R, p, V, theta, theta_dot, speeds, pk[21])
            motors = [(f"rotor {n!r}", m, rotor_torque[i], speeds[i])
                      for i, (n, m) in enumerate(zip(plant.rotor_names, plant.motors)) if m is not None]
        motors += [(f"joint {j.name!r}", j.motor, tau[k], theta_dot[k])
                   for k, j in enumerate(plant.joints) if j.motor is not None]
        for label, mot, torque, speed in (motors if self.motor_limits else []):
            if mot.voltage_max is not None:
                c.append(motor_voltage(mot, torque, speed))
                rows.append((f"voltage of {label} [V]", -mot.voltage_max, mot.voltage_max, "motor"))
            if mot.current_max is not None:
                c.append(motor_current(mot, torque))
                rows.append((f"current of {label} [A]", -mot.current_max, mot.current_max, "motor"))
        if plant.aero and plant.vehicle.wings:
            for wing, va in zip(plant.vehicle.wings, plant.wing_airflow(R, p, V, theta, theta_dot, pk[21])):
                a_s = wing.aero.get("alpha_stall") if hasattr(wing.aero, "get") else None
                if a_s is None:
                    continue
                ta = float(np.tan(a_s))
                c += [-va[2] - ta * va[0], va[2] - ta * va[0]]
                rows += [(f"angle of attack of wing {wing.name!r} ≤ {a_s:g} rad", -np.inf, 0.0, "stall"),
                         (f"angle of attack of wing {wing.name!r} ≥ −{a_s:g} rad", -np.inf, 0.0, "stall")]
        if self.scene is not None:
            c, rows = c + self._scene_rows(R, p, V, x[12:12 + self.nz], u, pk, h), rows + self._scene_row_labels()
        if not c:
            return None, []
        return ca.Function("shooting_path", [x, u, pk0, h0], [ca.vertcat(*c)], ["x", "u", "p", "h"], ["c"]), rows

    def _scene_rows(self, R, p, V, z, u, pk, h):
        """The scene's rows of one stage (:mod:`optimal_control.scene`): one smooth clearance row
        per obstacle (``≥ 0``) at the node position ``p`` [m, {s}], the same at the middle of the
        interval, at the position extrapolated to second order from the node,
        ``p + (h/2) ṗ + (h²/8) p̈`` with ``ṗ = R v`` and ``p̈ = R (v̇ + ω × v)`` (``v̇`` from the
        plant's dynamics with the interval's control), then per gate the three linear rows
        ``(n, e_w, e_h)·(p − c)`` (bounded only at the gate's node, :meth:`constraint_bounds`).
        The replay measures the true closest approach between the nodes."""
        sc = self.scene
        Vd, _, _ = self.rates(R, p, V, z, u, pk[21])
        w, v = V[0:3], V[3:6]
        pm = p + (h / 2) * (R @ v) + (h * h / 8) * (R @ (Vd[3:6] + ca.cross(w, v)))
        need = self.clearance + sc.allowance  # the allowance for the path between the samples
        c = sc.clearance_rows(p, need) + sc.clearance_rows(pm, need)
        for g in sc.gates:
            A = g.axes
            c += [ca.dot(ca.DM(A[i]), p - ca.DM(g.center)) for i in range(3)]
        return c

    def _scene_row_labels(self):
        rows = [(f"clearance of {o.label()} at the node [m or m²]", 0.0, np.inf, "scene") for o in self.scene.obstacles]
        rows += [(f"clearance of {o.label()} mid-interval [m or m²]", 0.0, np.inf, "scene")
                 for o in self.scene.obstacles]
        for j, g in enumerate(self.scene.gates):
            rows += [(f"{g.label()} #{j + 1}: {axis} [m]", -np.inf, np.inf, f"gate{j}")
                     for axis in ("offset from its plane", "offset across", "offset up")]
        return rows

    def check(self, problem: OCProblem) -> None:
        super().check(problem)
        mine = None if self.scene is None else self.scene.digest
        theirs = None if getattr(problem, "scene", None) is None else problem.scene.digest
        if mine != theirs:
            raise ValueError(f"the problem's scene ({theirs or 'none'}) is not the one this NLP was built with "
                             f"({mine or 'none'}): build a Planner with scene=problem.scene")
        free = getattr(problem, "duration_bounds", None) is not None
        if free != (self.time_weight is not None) or (free and problem.time_weight != self.time_weight):
            raise ValueError(f"the problem's final time is {'free' if free else 'fixed'}"
                             + (f" (time weight {problem.time_weight:g})" if free else "")
                             + f"; this NLP was built for a {'free' if self.time_weight is not None else 'fixed'} one"
                             + (f" (time weight {self.time_weight:g})" if self.time_weight is not None else "")
                             + ": build a Planner with time_weight=problem.time_weight")
        if problem.waypoints and self.integrator == "se3-exp-rk4":
            raise ValueError("waypoints need an SO(3) × R³ integrator; choose so3xr3-cayley-rk5")
        if problem.wing_stall_limits and not any(r[3] == "stall" for r in self.path_rows):
            raise ValueError("wing_stall_limits needs path constraints: solver 'ipopt' and a vehicle "
                             "whose wings have an analytic model with alpha_stall")

    def check_boundaries(self, problem: OCProblem) -> None:
        """Bounded or free boundary components need IPOPT (fatrop's terminal rows are equalities)
        and, for position and attitude, an SO(3) × R³ integrator (the chart offset ``s`` is then
        the world position minus the chart centre's; SE(3) charts mix rotation and position)."""
        loose = _loose_components(problem)
        if loose and self.solver != "ipopt":
            raise ValueError(f"bounded or free boundary components ({loose}) need solver 'ipopt'; "
                             f"with {self.solver!r} both boundary states are fixed")
        pose = _loose_components(problem, ("x", "y", "z", "attitude"))
        if pose and self.integrator == "se3-exp-rk4":
            raise ValueError(f"bounded or free boundary positions or attitudes ({pose}) need an "
                             "SO(3) × R³ integrator (so3xr3-cayley-rk5 or so3xr3-cayley-rk4)")

    def boundary_rows(self, problem: OCProblem, end: str) -> list[tuple[int, float, float]]:
        """``(row, lo, hi)``: the entries of the node state ``x_0`` (``end="initial"``) or ``x_N``
        (``"final"``) that are bounded or free, with their bounds in the NLP's coordinates:
        position axes as the chart offset ``s = p − p̄`` (``p̄`` the boundary pose's position, the
        chart centre there), the attitude's ``r`` free (three rows), twist rows directly, joint
        positions and rates directly, rotor speeds scaled by ``speed_scale``."""
        b = problem.initial if end == "initial" else problem.final
        m, sc = self.m, self.speed_scale
        joints = list(self.plant.joint_names)
        rotors = list(self.plant.rotor_names)
        out = []
        for name, (lo, hi) in problem.boundary_bounds(end).items():
            if name in ("x", "y", "z"):
                i = "xyz".index(name)
                out.append((3 + i, lo - b.pose[i, 3], hi - b.pose[i, 3]))
            elif name == "attitude":
                out += [(i, -np.inf, np.inf) for i in range(3)]
            elif name in TWIST_COMPONENTS:  # thesis order (ω, v): state rows 6..11
                out.append((6 + TWIST_COMPONENTS.index(name), lo, hi))
            elif name.endswith(".rate") and name[:-5] in joints:
                out.append((12 + m + joints.index(name[:-5]), lo, hi))
            elif name in joints:
                out.append((12 + joints.index(name), lo, hi))
            else:
                out.append((12 + 2 * m + rotors.index(name), lo / sc, hi / sc))
        return out

    def constraint_bounds(self, problem: OCProblem):
        """``(lbg, ubg)`` of the NLP for ``problem``: gap rows 0; terminal rows ``x_N − x_f`` 0
        for the fixed components, ``[lo, hi] − x_f`` for the bounded or free ones
        (:meth:`boundary_rows`); path rows by :meth:`_path_function` (stall rows only when
        ``problem.wing_stall_limits``)."""
        lbg, ubg = np.array(self.nlp.lbg, dtype=float), np.array(self.nlp.ubg, dtype=float)
        rows = self.boundary_rows(problem, "final")
        if rows:
            self.check_boundaries(problem)
            xf = self.terminal_state(problem)
            base = self.N * self.nx
            for r, lo, hi in rows:
                lbg[base + r], ubg[base + r] = lo - xf[r], hi - xf[r]
        if self.time_weight is not None:  # the terminal time scale is free (its bounds are the nodes')
            base = self.N * self.nx
            lbg[base + self.nx - 1], ubg[base + self.nx - 1] = -np.inf, np.inf
        nc = len(self.path_rows)
        if nc:
            lo = np.array([r[1] for r in self.path_rows], dtype=float)
            hi = np.array([(r[2] if r[3] != "stall" else problem.stall_free_speed if problem.wing_stall_limits
                            else np.inf) for r in self.path_rows], dtype=float)
            LO, HI = np.tile(lo, (self.N, 1)), np.tile(hi, (self.N, 1))
            if self.scene is not None:
                self._gate_bounds(problem, LO, HI)
            lbg[-self.N * nc:] = LO.ravel()
            ubg[-self.N * nc:] = HI.ravel()
        return lbg, ubg

    def event_node(self, problem: OCProblem, t: float) -> int:
        """The node ``1 … N−1`` nearest the time ``t`` [s] (a gate or waypoint there)."""
        return int(min(max(round(t / (problem.duration / self.N)), 1), self.N - 1))

    def time_scale_bounds(self, problem: OCProblem) -> tuple[float, float]:
        """Bounds of the time scale ``σ = T / problem.duration`` from ``problem.duration_bounds``."""
        lo, hi = problem.duration_bounds
        return lo / problem.duration, hi / problem.duration

    def _gate_bounds(self, problem: OCProblem, LO, HI) -> None:
        """Per gate, at its node: in the plane, within the rectangle shrunk by the clearance."""
        times = problem.gate_times
        if self.scene.gates and times is None:
            raise ValueError("the scene's gates need their times: Planner.solve resolves them "
                             "(problem.gate_times)")
        kinds = [r[3] for r in self.path_rows]
        for j, g in enumerate(self.scene.gates):
            cols = [i for i, kd in enumerate(kinds) if kd == f"gate{j}"]
            k = self.event_node(problem, times[j])
            hw, hh = 0.5 * g.width - self.clearance, 0.5 * g.height - self.clearance
            if hw <= 0 or hh <= 0:
                raise ValueError(f"{g.label()} ({g.width:g} m × {g.height:g} m) is too small for the vehicle: "
                                 f"its clearance (bounding sphere + margin) is {self.clearance:.3f} m")
            LO[k, cols], HI[k, cols] = (0.0, -hw, -hh), (0.0, hw, hh)

    def _build_sx(self, F) -> NLP:
        """The same NLP as one expanded SX graph (for solvers that derive their own functions)."""
        N = self.N
        nx, nu = self.nx, self.nu
        tf = ca.SX.sym("tf")
        P = ca.SX.sym("P", _NP, N)
        X = [ca.SX.sym(f"x{k}", nx) for k in range(N + 1)]
        U = [ca.SX.sym(f"u{k}", nu) for k in range(N)]
        g, J, w = [], 0, []
        for k in range(N):
            xn, Lk = F(X[k], U[k], P[:, k], tf / N)
            g.append(X[k + 1] - xn)
            J = J + Lk
            w += [X[k], U[k]]
        w.append(X[N])
        # terminal state as an equality constraint (fatrop stalls on a stage whose every state is
        # fixed by lbx = ubx), its value as parameters
        xf = ca.SX.sym("xf", nx)
        g.append(X[N] - xf)
        gs = ca.vertcat(*g)
        ng = gs.numel()
        return NLP(x=ca.vertcat(*w), p=ca.vertcat(tf, ca.vec(P), xf), f=J / (self.objective_rate * tf), g=gs,
                   lbg=np.zeros(ng), ubg=np.zeros(ng), J=J, equality=[True] * ng, stagewise=True)

    # -- numeric maps ------------------------------------------------------------------
    def _split(self, x):
        N = self.N
        nx, nu = self.nx, self.nu
        xs = np.empty((N + 1, nx))
        us = np.empty((N, nu))
        i = 0
        for k in range(N):
            xs[k] = x[i:i + nx]
            i += nx
            us[k] = x[i:i + nu]
            i += nu
        xs[N] = x[i:i + nx]
        return xs, us

    def _join(self, xs, us):
        parts = []
        for k in range(self.N):
            parts += [xs[k], us[k]]
        parts.append(xs[self.N])
        return np.concatenate(parts)

    def parameters(self, problem: OCProblem, guess: Guess) -> np.ndarray:
        P = np.empty((_NP, self.N))
        h = problem.duration / self.N
        for k in range(self.N):
            Tk, Tk1 = guess.poses[k], guess.poses[k + 1]
            P[0:9, k] = Tk[:3, :3].flatten(order="F")
            if self.integrator == "se3-exp-rk4":
                dT = lie.inverse(Tk1) @ Tk
                P[9:18, k] = dT[:3, :3].flatten(order="F")
                P[18:21, k] = dT[:3, 3]
            else:
                P[9:18, k] = (Tk1[:3, :3].T @ Tk[:3, :3]).flatten(order="F")
                P[18:21, k] = Tk[:3, 3] - Tk1[:3, 3]
            P[21, k] = k * h
            P[22:25, k] = Tk[:3, 3]
        return np.concatenate([[problem.duration], P.flatten(order="F"), self.terminal_state(problem)])

    def terminal_state(self, problem: OCProblem) -> np.ndarray:
        """``x_f``: zero chart coordinates (the chart centre is the target pose), the target
        twist, joint positions and rates and scaled rotor speeds (the terminal equality rows)."""
        b = problem.final
        return np.concatenate([np.zeros(6), b.twist, b.joint_positions, b.joint_rates,
                               b.speeds / self.speed_scale, [1.0] if self.time_weight is not None else []])

    def state_bounds(self, problem: OCProblem):
        """Node bounds ``(lo, hi)`` of ``z = (θ, θ̇, w)``: joint position and velocity limits of
        the URDF (velocities tightened by ``problem.max_joint_rate``), rotor-speed bounds (scaled)."""
        sc = self.speed_scale
        js = self.plant.joints
        vel = problem.joint_rate_limits
        lo = np.concatenate([[j.lower for j in js], -vel, problem.speed_min / sc])
        hi = np.concatenate([[j.upper for j in js], vel, problem.speed_max / sc])
        if self.time_weight is not None:  # the time scale σ
            a, b = self.time_scale_bounds(problem)
            lo, hi = np.append(lo, a), np.append(hi, b)
        return lo, hi

    def bounds(self, problem: OCProblem, guess: Guess | None = None):
        """``(lbx, ubx)``: state and control bounds; ``guess`` (its poses are the chart centres) is
        needed for a minimum altitude."""
        N, inf = self.N, np.inf
        zlo, zhi = self.state_bounds(problem)
        lo_x = np.concatenate([np.full(12, -inf), zlo])
        hi_x = np.concatenate([np.full(12, inf), zhi])
        xl = np.tile(lo_x, (N + 1, 1))
        xu = np.tile(hi_x, (N + 1, 1))
        if problem.max_body_rate is not None:  # ω in {b} at every node
            xl[:, 6:9], xu[:, 6:9] = -problem.max_body_rate, problem.max_body_rate
        if problem.min_altitude is not None:
            if self.integrator == "se3-exp-rk4":
                raise ValueError("min_altitude needs an SO(3) × R³ integrator (positions are chart "
                                 "offsets there); choose so3xr3-cayley-rk5")
            if guess is None:
                raise ValueError("min_altitude: bounds() needs the guess (chart centres)")
            xl[:, 5] = problem.min_altitude - np.asarray(guess.poses)[:, 2, 3]
        for w in problem.waypoints:  # the body origin at the waypoint at its node (p = p̄ + s)
            if self.integrator == "se3-exp-rk4" or guess is None:
                raise ValueError("waypoints need an SO(3) × R³ integrator and the guess (chart centres)")
            if w.time is None:
                raise ValueError("waypoint times are resolved by Planner.solve (problem.waypoints)")
            k = self.event_node(problem, w.time)
            xl[k, 3:6] = xu[k, 3:6] = w.position - np.asarray(guess.poses)[k, :3, 3]
        if problem.hold_level:
            if self.integrator == "se3-exp-rk4" or guess is None or any(
                    abs(T[2, 2] - 1.0) > 1e-12 for T in guess.poses):
                raise ValueError("hold_level needs an SO(3) × R³ integrator and a level guess (chart "
                                 "centres with zero roll and pitch): then R = R̄ cay(r) is level iff "
                                 "r_x = r_y = 0")
            xl[:, 0:2] = xu[:, 0:2] = 0.0
        b = problem.initial  # x_0 fixed by the bounds (but its bounded or free components);
        # x_N by the terminal rows (constraint_bounds)
        node_lo, node_hi = xl[0].copy(), xu[0].copy()
        x0 = np.concatenate([np.zeros(6), b.twist, b.joint_positions, b.joint_rates, b.speeds / self.speed_scale])
        xl[0] = xu[0] = x0 if self.time_weight is None else np.append(x0, 1.0)
        if self.time_weight is not None:  # σ_0 free within its bounds
            xl[0, -1], xu[0, -1] = node_lo[-1], node_hi[-1]
        rows = self.boundary_rows(problem, "initial")
        if rows:
            self.check_boundaries(problem)
        for r, lo, hi in rows:  # within the bounds every node has (limits, altitude, level)
            xl[0, r], xu[0, r] = max(lo, node_lo[r]), min(hi, node_hi[r])
        ul = np.full((N, self.nu), -inf)
        uu = np.full((N, self.nu), inf)
        if self.m and not self.acceleration_control:  # torques within the effort limits (û = τ / scale)
            eff = np.array([j.effort for j in self.plant.joints], dtype=float) / self.tau_scale
            ul[:, self.n:] = -eff
            uu[:, self.n:] = eff
        return self._join(xl, ul), self._join(xu, uu)

    def initial_point(self, problem: OCProblem, guess: Guess) -> np.ndarray:
        self._check_guess(problem, guess)
        N, sc, m = self.N, self.speed_scale, self.m
        s = np.linspace(0.0, 1.0, N + 1)[:, None]
        q0, qf = problem.initial.joint_positions, problem.final.joint_positions
        if guess.joint_positions is not None:  # a guess that carries its joints (trim sequence)
            theta = np.asarray(guess.joint_positions, dtype=float)
            theta_dot = (np.gradient(theta, problem.duration / N, axis=0) if guess.joint_rates is None
                         else np.asarray(guess.joint_rates, dtype=float))
        else:
            theta = (1 - s) * q0[None, :] + s * qf[None, :]
            theta_dot = np.repeat(((qf - q0) / problem.duration)[None, :], N + 1, axis=0)
        xs = np.concatenate([np.zeros((N + 1, 6)), guess.twists, theta, theta_dot, guess.speeds / sc], axis=1)
        if self.time_weight is not None:  # the guess's own duration: σ = 1
            xs = np.concatenate([xs, np.ones((N + 1, 1))], axis=1)
        for k, b in ((0, problem.initial), (N, problem.final)):
            xs[k, 6:12] = b.twist
            xs[k, 12 + m:12 + 2 * m] = b.joint_rates
            xs[k, 12 + 2 * m:12 + 2 * m + self.n] = b.speeds / sc
        return self._join(xs, self.initial_controls(problem, xs, guess.joint_positions is not None))

    def initial_controls(self, problem: OCProblem, xs: np.ndarray, joint_accelerations: bool = False) -> np.ndarray:
        """Controls of the initial point: the rotor-speed rates of the guess; with
        ``joint_accelerations`` (a guess that carries its joints) and joints driven by acceleration,
        the joint accelerations that join the guess's joint rates, else zero joint inputs."""
        h = problem.duration / self.N
        wdot = np.diff(xs[:, 12 + 2 * self.m:12 + 2 * self.m + self.n], axis=0) / h
        uj = np.zeros((self.N, self.m))
        if self.m and self.acceleration_control and joint_accelerations:
            uj = np.diff(xs[:, 12 + self.m:12 + 2 * self.m], axis=0) / h / self.tau_scale[None, :]
        return np.concatenate([wdot, uj], axis=1)

    def chart_pose(self, T_centre: np.ndarray, xi: np.ndarray) -> np.ndarray:
        """The pose of chart coordinates ``xi = (r, s)`` about the chart centre ``T_centre`` (4×4)."""
        if self.integrator == "se3-exp-rk4":
            return T_centre @ lie.exp6(xi)
        return lie.se3(T_centre[:3, :3] @ lie.cayley3(xi[0:3]), T_centre[:3, 3] + xi[3:6])

    def _check_guess(self, problem: OCProblem, guess: Guess) -> None:
        if guess.N != self.N:
            raise ValueError(f"initial guess has {guess.N} intervals; the NLP has N={self.N}")
        for k, T in ((0, problem.initial.pose), (self.N, problem.final.pose)):
            if np.linalg.norm(guess.poses[k] - T) > 1e-9:
                raise ValueError(f"multiple shooting needs a guess whose pose at node {k} is the "
                                 f"boundary pose (it is the chart centre there)")

    def unpack(self, problem: OCProblem, guess: Guess, x: np.ndarray) -> Unpacked:
        xs, us = self._split(np.asarray(x, dtype=float).ravel())
        N, n, m, sc = self.N, self.n, self.m, self.speed_scale
        T = problem.duration * (float(xs[0, -1]) if self.time_weight is not None else 1.0)  # the plan's duration
        t = np.linspace(0.0, T, N + 1)
        poses = np.array([self.chart_pose(guess.poses[k], xs[k, 0:6]) for k in range(N + 1)])
        speeds = sc * xs[:, 12 + 2 * m:12 + 2 * m + n]

        def speed_function(tq: float, _t=t, _s=speeds):
            return np.array([np.interp(tq, _t, _s[:, i]) for i in range(_s.shape[1])])

        extra = {}
        if m:
            inputs = us[:, n:] * self.tau_scale[None, :]
            torques = inputs if not self.acceleration_control else np.full_like(inputs, np.nan)
            h = T / N

            def input_function(tq: float, _u=inputs):
                k = int(min(max(np.floor(tq / h), 0), N - 1))
                return _u[k].copy()

            extra = {"joint_positions": xs[:, 12:12 + m].copy(), "joint_rates": xs[:, 12 + m:12 + 2 * m].copy(),
                     "joint_torques": torques, "joint_input_function": input_function,
                     "joint_actuation": self.plant.actuation, "joint_inputs": inputs}
        return Unpacked(t, poses, xs[:, 6:12].copy(), speeds, speed_function, "linear", extra)
