"""Solver options and dispatch: a :class:`Planner` builds the NLP once and solves it many times.

``Planner(plant, N, transcription, solver, objective)`` builds the transcription's NLP and the
CasADi ``nlpsol`` (IPOPT or fatrop) once — for the compiled shooting transcription from the
oracle library of :mod:`optimal_control.stagewise` and :mod:`optimal_control.compiled`; :meth:`Planner.solve` then solves any problem
of that family (new targets, durations, boundary values and initial guesses enter as
parameters, bounds and ``x0``). Timings: ``solve_time`` is ``time.perf_counter()`` around the
solver call only; ``solver_wall_time`` is the solver's own ``t_wall_total``; building is
reported separately as ``build_time``.

Solvers
-------
* ``"ipopt"``: exact Hessian of the Lagrangian (CasADi AD), MUMPS, ``tol = 1e-8``,
  ``constr_viol_tol = 1e-9``. Success only on ``return_status == "Solve_Succeeded"``.
* ``"fatrop"``: the structure-exploiting interior-point solver shipped with CasADi 3.8, for
  stage-wise NLPs (multiple shooting); CasADi detects the stages from the variable and
  constraint layout. Success on fatrop's own ``success`` flag. It runs in a forked child
  process (:class:`SolverWorker`, forked once per planner and reused) that is stopped after
  ``fatrop_timeout`` (fatrop 1.1.8 can hang on small problems).

Every result also has its constraint violation recomputed here from ``g(x, p)`` and the
bounds; :attr:`PlanResult.success` needs both.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import time
import weakref

import casadi as ca
import numpy as np

from .guess import Guess, flat_guess, hermite_guess, reference_guess, trim_sequence_guess
from .plant import Plant
from .problem import OCProblem, make_objective
from .result import FinalTolerance, PlanResult
from .transcriptions.base import Transcription

TRANSCRIPTIONS = ("shooting", "splines", "rotor-bodies")
SOLVERS = ("ipopt", "fatrop")


def make_transcription(name: str, plant: Plant, N: int, objective, compiled: bool = True,
                       steps: int | None = None, solver: str = "ipopt", compiler_flags=None,
                       integrator: str | None = None, motor_limits: bool = True,
                       threads: int | None = None, scene=None, time_weight: float | None = None) -> Transcription:
    """Transcription by name: ``"shooting"`` (Lie-group multiple shooting), ``"splines"``
    (thesis-faithful cubic splines) or ``"rotor-bodies"`` (multiple shooting of the full multibody
    vehicle, motor torques as controls); the last two plan rigid vehicles only. ``integrator``
    selects the Runge–Kutta–Munthe-Kaas scheme of the shooting transcriptions
    (:data:`optimal_control.transcriptions.shooting.INTEGRATORS`). ``scene``
    (:class:`~optimal_control.scene.Scene`): its rows are built into the shooting transcription's
    path constraints (IPOPT only)."""
    if time_weight is not None and name != "shooting":
        raise ValueError(f"a free final time needs transcription 'shooting'; {name!r} has a fixed one")
    if scene is not None and name != "shooting":
        raise ValueError(f"a scene needs transcription 'shooting' (its obstacle rows are path constraints); "
                         f"{name!r} has none")
    if name == "shooting":
        from .transcriptions.shooting import MultipleShooting

        return MultipleShooting(plant, N, objective, steps=steps, compiled=compiled, solver=solver,
                                compiler_flags=compiler_flags, integrator=integrator,
                                motor_limits=motor_limits, threads=threads, scene=scene,
                                time_weight=time_weight)
    if name in ("rotor-bodies", "splines") and not plant.rigid:
        from .plant import PlantError

        raise PlantError(f"transcription {name!r} plans rigid vehicles only; {plant.name!r} has joints "
                         f"{list(plant.joint_names)} or wing/drag wrenches: use 'shooting'")
    if name == "rotor-bodies":
        import mavpin

        from .transcriptions.rotor_bodies import RotorBodyShooting

        vehicle = mavpin.load_vehicle(plant.vehicle.source if plant.vehicle is not None else plant.name,
                                      rotors="bodies")
        # interpreted: the multibody stage function is too large to compile quickly
        return RotorBodyShooting(plant, N, objective, vehicle, steps=steps, compiled=False,
                                 integrator=integrator)
    if name == "splines":
        from .transcriptions.splines import ThesisSplines

        return ThesisSplines(plant, N, objective)
    raise ValueError(f"unknown transcription {name!r}; choose one of {list(TRANSCRIPTIONS)}")


def solver_options(solver: str, nlp, tol: float, max_iter: int, jit: bool) -> dict:
    """CasADi ``nlpsol`` options for ``solver`` (see module docstring)."""
    opts: dict = {"print_time": False, "record_time": True, "calc_lam_p": False}
    if jit:
        opts.update({"jit": True, "compiler": "shell",
                     "jit_options": {"flags": ["-O1"], "verbose": False}})
    if solver == "ipopt":
        opts["ipopt"] = {"print_level": 0, "sb": "yes", "tol": tol, "constr_viol_tol": 0.1 * tol,
                         "max_iter": max_iter, "hessian_approximation": "exact",
                         "linear_solver": "mumps", "mu_strategy": "adaptive"}
    elif solver == "fatrop":
        if not nlp.stagewise:
            raise ValueError("fatrop needs a stage-wise NLP (transcription 'shooting')")
        opts["structure_detection"] = "auto"
        opts["equality"] = list(nlp.equality)
        opts["fatrop"] = {"print_level": int(os.environ.get("MAVPIN_FATROP_PRINT", "0")), "tol": tol, "constr_viol_tol": 0.1 * tol, "max_iter": max_iter}
    else:
        raise ValueError(f"unknown solver {solver!r}; choose one of {list(SOLVERS)}")
    return opts


COST_ON_STILL_AIR_TORQUE = ("min_torque", "min_power", "min_energy")
"""Objectives that read the rotor torque: on a plant with airflow-dependent rotors (issue 12) they
use its still-air value ``κ θ̇²``; a plan says so in its message."""


def default_compile_policy(plant: Plant):
    """``compiled`` of a :class:`Planner` left at its default (see there): ``False`` with
    ``MAVPIN_OCP_INTERPRETED=1``, ``True`` with ``MAVPIN_OCP_COMPILE=1``, else ``"background"``
    (the cached code, or interpreted functions while a background process compiles it) for
    every plant, rigid or not; ``"cached"`` with ``MAVPIN_OCP_BACKGROUND=0`` (compiled code only
    if it is in the cache). A fresh install's first ``mavpin plan phantom2`` thus answers in
    seconds instead of waiting for gcc (106 s at ``-O1`` on the 2-core VM)."""
    if os.environ.get("MAVPIN_OCP_INTERPRETED", "") in ("1", "true", "yes"):
        return False
    if os.environ.get("MAVPIN_OCP_COMPILE", "") in ("1", "true", "yes"):
        return True
    from .compiled import background_allowed

    return "background" if background_allowed() else "cached"


class Planner:
    """A built NLP and its solver for one (plant, N, transcription, solver, objective).

    Parameters
    ----------
    plant : the :class:`~optimal_control.plant.Plant`.
    N : number of intervals.
    transcription : ``"shooting"`` (default), ``"splines"`` or ``"rotor-bodies"``.
    solver : ``"ipopt"`` (default) or ``"fatrop"``.
    objective : objective name or callable (see :mod:`optimal_control.problem`).
    tol : optimality tolerance; the constraint-violation tolerance of success is ``tol`` too.
    jit : CasADi ``jit`` of the whole NLP (slow to build; for the interpreted transcriptions).
    compiled : compiled stage functions and NLP oracle library for the shooting transcription
        (``True``, ``False``, ``"background"`` or ``"cached"``; default ``None``:
        :func:`default_compile_policy`, ``"background"``: the compiled code if it is in the cache,
        else interpreted functions for this planner while a detached, low-priority process
        compiles the code for later planners (one note on stderr; a rigid plant's code takes
        35–110 s of gcc, a plant with joints or wings 5–30× more; a phantom2 plan then
        solves about 4× as fast, a tiltrotor plan 13×) — ``MAVPIN_OCP_BACKGROUND=0`` (``"cached"``)
        uses compiled code only if it is already cached, and starts no compile, ``MAVPIN_OCP_COMPILE=1`` compiles every plant
        before planning, ``MAVPIN_OCP_INTERPRETED=1`` never compiles).
    compiler_flags : C compiler flags of the stage code (default ``$MAVPIN_OCP_CFLAGS`` or
        ``-O1``; ``("-O2", "-march=native")`` runs about 1.2× as fast and takes about 65 s instead
        of 35 s to compile once per vehicle and objective).
    integrator : Runge–Kutta–Munthe-Kaas scheme of the shooting transcriptions
        (:mod:`.transcriptions.shooting`): ``"so3xr3-cayley-rk5"`` (default: SO(3) × R³ with the
        Cayley map, Butcher's order-5 tableau, the cheapest exact derivatives),
        ``"so3xr3-cayley-rk4"``, or ``"se3-exp-rk4"`` (SE(3) with the exponential, the thesis's
        group).
    steps : steps per interval (default: the integrator's, 1 for rk5 and 2 for rk4; with one
        RK4 step the plans of the thesis cases at N = 50 miss the target by up to 2.6 mm on
        replay, with one RK5 step by 8e−6 m).
    motor_limits : the motors' voltage and current limits as path constraints (IPOPT; default
        True). The replay checks them in any case.
    threads : threads that evaluate the stage Jacobians and Hessians of the shooting
        transcription (default ``$MAVPIN_OCP_THREADS``, else the CPUs available, at most 4).
    fatrop_timeout : seconds after which a fatrop solve (run in a forked child process) is
        stopped and reported as failed (``status="fatrop_timeout"``) instead of hanging.
    scene : a :class:`~optimal_control.scene.Scene` whose obstacle and gate rows are built into
        the NLP (shooting, IPOPT; ``docs/scenes.md``): a planner solves the problems of that scene
        only (``problem.scene``), and their default guess is the scene-aware one
        (:func:`optimal_control.scene_guess.scene_guess`). The compiled stage code is cached per
        scene (its rows are part of it).
    time_weight : ``None`` (default): problems of a fixed duration; a number ``w ≥ 0``: problems
        with a free final time (``problem.duration_bounds``) and the cost ``J + w · J_hover_rate · T``
        (:class:`~optimal_control.problem.OCProblem`; shooting with IPOPT).
    """

    def __init__(self, plant: Plant, N: int = 50, transcription: str = "shooting",
                 solver: str = "ipopt", objective="min_torque", *, tol: float = 1e-8,
                 max_iter: int = 500, jit: bool = False, compiled: bool | None = None,
                 steps: int | None = None, fatrop_timeout: float = 60.0, compiler_flags=None,
                 integrator: str | None = None, motor_limits: bool = True, threads: int | None = None,
                 scene=None, time_weight: float | None = None):
        if solver not in SOLVERS:
            raise ValueError(f"unknown solver {solver!r}; choose one of {list(SOLVERS)}")
        if compiled is None:
            compiled = default_compile_policy(plant)
        t0 = time.perf_counter()
        self.plant = plant
        self.objective = make_objective(objective, plant)
        self.transcription = make_transcription(transcription, plant, N, self.objective, compiled, steps,
                                                solver=solver, compiler_flags=compiler_flags,
                                                integrator=integrator, motor_limits=motor_limits,
                                                threads=threads, scene=scene, time_weight=time_weight)
        self.scene = scene
        self.solver_name = solver
        self.fatrop_timeout = float(fatrop_timeout)
        self.tol = float(tol)
        nlp = self.transcription.nlp
        prob = {"x": nlp.x, "p": nlp.p, "f": nlp.f, "g": nlp.g}
        opts = solver_options(solver, nlp, self.tol, max_iter, jit)
        opts.update(nlp.options)
        name = f"{transcription.replace('-', '_')}_{solver}"
        # a compiled oracle library holds every function the solver calls
        self.nlpsol = ca.nlpsol(name, solver, nlp.library if nlp.library else prob, opts)
        self._g = ca.Function("g", [nlp.x, nlp.p], [nlp.g])
        self._J = ca.Function("J", [nlp.x, nlp.p], [nlp.J])
        self._worker = None  # fatrop runs in a SolverWorker child (created at the first solve)
        self.build_time = time.perf_counter() - t0

    @property
    def N(self) -> int:
        return self.transcription.N

    def solve(self, problem: OCProblem, guess: Guess | None = None, *, verify: bool = True,
              final_tolerance: FinalTolerance | None = None, start: PlanResult | None = None) -> PlanResult:
        """Solve ``problem`` from ``guess`` and, with ``verify`` (default), replay the plan through
        Pinocchio (:func:`optimal_control.replay.replay`): the result succeeds only if the replay
        reaches the final condition within ``final_tolerance`` (default :class:`FinalTolerance`:
        1e−3 m, 1e−3 rad, 1e−3 m/s, 1e−3 rad/s) and keeps the limits. ``verify=False`` skips the
        replay (``result.verified`` is then false and the summary says so).

        The default guess is :func:`~optimal_control.guess.flat_guess` (attitudes and rotor speeds
        from differential flatness; the smooth :func:`~optimal_control.guess.reference_guess` for
        vehicles that are not flat in that sense or a level path; when a boundary state moves, e.g.
        a trimmed flight, :func:`~optimal_control.guess.trim_sequence_guess` for a vehicle with
        actuated joints (a tilt-wing transition through quasi-steady trims) and
        :func:`~optimal_control.guess.hermite_guess` for a rigid one); the time taken to make it is reported as
        ``result.extra["guess_time"]`` [s], beside ``solve_time``.

        ``start``: a result of a planner of the same transcription and ``N`` (e.g. of another
        objective, without the stall rows, or with fewer integrator steps) whose solution is the
        starting point (a continuation step; its guess's chart centres are kept, ``guess`` is
        ignored). The points of a result and of this problem's bounds are clipped together.
        """
        tr = self.transcription
        tr.check(problem)
        guess_time = 0.0
        scene_info = None
        if problem.scene is not None or problem.waypoints:
            t0 = time.perf_counter()
            problem, guess, scene_info = self._resolve_scene(problem, guess if start is None else start.extra["guess"])
            guess_time = time.perf_counter() - t0
        if start is not None:
            if start.N != tr.N or start.transcription != tr.name or "guess" not in start.extra:
                raise ValueError(f"start: a {start.transcription} result at N={start.N} cannot start a "
                                 f"{tr.name} NLP at N={tr.N}")
            guess = start.extra["guess"]
        if guess is None:
            t0 = time.perf_counter()
            moving = np.any(problem.initial.twist != 0) or np.any(problem.final.twist != 0)
            guess = (trim_sequence_guess(problem, tr.N) if moving and problem.plant.n_joints else
                     hermite_guess(problem, tr.N) if moving else
                     reference_guess(problem, tr.N) if problem.hold_level else flat_guess(problem, tr.N))
            guess_time = time.perf_counter() - t0
        p = tr.parameters(problem, guess)
        lbx, ubx = tr.bounds(problem, guess)
        x0 = tr.initial_point(problem, guess)  # also checks the guess against the problem's boundary poses
        x0 = np.clip(x0 if start is None else start.extra["x"], lbx, ubx)
        lbg, ubg = tr.constraint_bounds(problem)
        bad = _boundary_speed_problem(problem)
        if bad:
            return self._result(problem, guess, x0, p, lbx, ubx, lbg, ubg, guess_time,
                                status="Infeasible_Boundary_Conditions", solver_success=False, iterations=0,
                                solve_time=0.0, wall=0.0, message=bad)
        args = dict(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        if self.solver_name == "fatrop":
            if self._worker is None:
                self._worker = SolverWorker(self.nlpsol)
            out = self._worker.solve(args, self.fatrop_timeout)
            if out is None:
                msg = (f"fatrop did not return within {self.fatrop_timeout:g} s and was stopped (fatrop "
                       "1.1.8 in CasADi 3.8 can hang in its first iteration on some small problems); "
                       "use solver 'ipopt'")
                return self._result(problem, guess, x0, p, lbx, ubx, lbg, ubg, guess_time, status="fatrop_timeout",
                                    solver_success=False, iterations=0, solve_time=self.fatrop_timeout,
                                    wall=float("nan"), message=msg)
            x, st, dt = out
        else:
            t0 = time.perf_counter()
            sol = self.nlpsol(**args)
            dt = time.perf_counter() - t0
            st = self.nlpsol.stats()
            x = np.asarray(sol["x"]).ravel()
        status = str(st.get("return_status", ""))
        if self.solver_name == "ipopt":
            ok = status == "Solve_Succeeded"
        else:
            ok = bool(st.get("success", False))
            status = f"fatrop_{'success' if ok else 'failure'} (return_status {status})"
        wall = float(st.get("t_wall_total", np.nan))
        message = "" if ok else f"solver did not succeed ({status})"
        if getattr(problem.plant, "airflow_rotors", False) and problem.objective.name in COST_ON_STILL_AIR_TORQUE:
            note = (f"objective {problem.objective.name!r} uses the still-air rotor torque k_d w^2 "
                    "(the rotors' airflow model acts in the dynamics and the motor limits, not in the cost)")
            message = f"{message}; {note}" if message else note
        res = self._result(problem, guess, x, p, lbx, ubx, lbg, ubg, guess_time, status=status, solver_success=ok,
                           iterations=int(st.get("iter_count", -1)), solve_time=dt, wall=wall,
                           message=message)
        if final_tolerance is not None:
            res.final_tolerance = final_tolerance
        if scene_info is not None:
            res.extra.update(scene_info)
        if verify and np.all(np.isfinite(x)):
            from .replay import replay

            replay(res)
        return res

    def _resolve_scene(self, problem: OCProblem, guess: Guess | None):
        """``(problem, guess, info)`` for a problem with a scene or waypoints: end points checked
        against the obstacles (:func:`~optimal_control.scene.check_end_points`), the waypoints'
        and gates' times resolved (given, else when the scene-aware path reaches them), the guess
        (given, else :func:`~optimal_control.scene_guess.scene_guess`); ``info`` for the result
        (``result.extra``): ``scene``, ``vehicle_radius``, ``waypoints``, ``gate_times``,
        ``scene_guess`` (method, path length)."""
        import dataclasses

        from .scene import Scene, Waypoint, check_end_points
        from .scene_guess import scene_guess

        tr = self.transcription
        scene = problem.scene or Scene(name="waypoints")
        radius = getattr(tr, "vehicle_radius", 0.0)
        clearance = getattr(tr, "clearance", 0.0)
        check_end_points(scene, clearance, {"start": problem.initial.pose[:3, 3],
                                            "target": problem.final.pose[:3, 3]})
        need_times = (any(w.time is None for w in problem.waypoints) or
                      (problem.gate_times is None and any(g.time is None for g in scene.gates)))
        info = {"scene": problem.scene, "vehicle_radius": radius}
        if guess is None or need_times:
            g, gi = scene_guess(problem, tr.N, clearance)
            info["scene_guess"] = {"method": gi["method"], "length_m": gi["length_m"]}
            vt = gi["via_times"]
            guess = g if guess is None else guess
        wps = tuple(w if w.time is not None else Waypoint(w.position, vt[f"waypoint {i}"])
                    for i, w in enumerate(problem.waypoints))
        gate_times = problem.gate_times
        if gate_times is None and scene.gates:
            gate_times = tuple(g.time if g.time is not None else vt[f"gate {j}"] for j, g in enumerate(scene.gates))
        h = problem.duration / tr.N
        snap = lambda t: tr.event_node(problem, t) * h  # noqa: E731 - the node a time falls on
        wps = tuple(Waypoint(w.position, snap(w.time)) for w in wps)
        if gate_times is not None:
            gate_times = tuple(snap(t) for t in gate_times)
            if len(set(gate_times)) < len(gate_times):
                raise ValueError(f"two gates fall on the same node (times {list(gate_times)} s): use more "
                                 "intervals or give the gates' times")
        problem = dataclasses.replace(problem, waypoints=wps, gate_times=gate_times)
        info.update({"waypoints": wps, "gate_times": gate_times})
        return problem, guess, info

    def _result(self, problem, guess, x, p, lbx, ubx, lbg, ubg, guess_time, *, status,
                solver_success, iterations, solve_time, wall, message) -> PlanResult:
        tr = self.transcription
        g = np.asarray(self._g(x, p)).ravel()
        viol = max(0.0, float(np.max(np.concatenate([[0.0], lbg - g, g - ubg]))),
                   float(np.max(np.concatenate([[0.0], lbx - x, x - ubx]))))
        if not np.all(np.isfinite(g)):
            viol = float("inf")
        up = tr.unpack(problem, guess, x)
        res = PlanResult(
            transcription=tr.name, solver=self.solver_name, N=tr.N, duration=float(up.times[-1]),
            times=up.times, poses=up.poses, twists=up.twists, speeds=up.speeds,
            speed_function=up.speed_function, speed_interpolation=up.interpolation,
            status=status, solver_success=solver_success, iterations=iterations,
            objective=float(self._J(x, p)), hover_cost=problem.hover_cost,
            max_constraint_violation=viol, tolerance=self.tol, solve_time=solve_time,
            solver_wall_time=wall, build_time=self.build_time, message=message,
            objective_name=problem.objective.name, target_pose=problem.final.pose,
            target_twist=problem.final.twist, plant=problem.plant,
            extra={"x": x, "p": p, "guess_label": guess.label, "guess": guess, "objective": problem.objective,
                   "min_altitude": problem.min_altitude, "hold_level": problem.hold_level,
                   "final_free": problem.final_free, "initial_bounds": problem.boundary_bounds("initial"),
                   "final_bounds": problem.boundary_bounds("final"), "max_body_rate": problem.max_body_rate,
                   "joint_rate_limits": problem.joint_rate_limits,
                   "duration_bounds": problem.duration_bounds, "time_weight": problem.time_weight,
                   "acceleration_weight": getattr(self.transcription, "acceleration_weight", 0.0), **up.extra},
            joint_names=problem.plant.joint_names,
            joint_positions=up.extra.get("joint_positions"), joint_rates=up.extra.get("joint_rates"),
            joint_torques=up.extra.get("joint_torques"),
            target_joint_positions=problem.final.joint_positions,
            target_joint_rates=problem.final.joint_rates)
        res.extra["guess_time"] = guess_time
        return res


class SolverWorker:
    """A forked child process that runs ``nlpsol(**args)`` on request, stopped if it hangs.

    A guard for a solver that may never return (fatrop 1.1.8): :meth:`solve` sends the arguments
    to the child and waits at most ``timeout`` seconds; on timeout (or if the child died) the
    child is killed, ``None`` is returned, and the next call forks a fresh child. The child is
    forked once and then reused, so that its memory and caches are warm as in the parent: forking
    anew for every solve made each fatrop solve about 35 ms slower (copy-on-write page faults),
    measured at N = 50. The solve time is measured in the child around the solver call only.
    """

    def __init__(self, nlpsol):
        self.nlpsol = nlpsol
        self._proc = None
        self._conn = None
        weakref.finalize(self, SolverWorker._stop_process, self.__dict__)

    @staticmethod
    def _die_with_parent(parent: int) -> None:
        """The child must not outlive its parent: a hung fatrop child whose parent was killed
        (e.g. by a timeout) would otherwise spin on a CPU for ever. Linux: ``PR_SET_PDEATHSIG``;
        elsewhere a thread that exits when the parent is gone."""
        try:
            import ctypes
            import signal

            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(1, int(signal.SIGKILL), 0, 0, 0) == 0:  # PR_SET_PDEATHSIG = 1
                if os.getppid() != parent:  # the parent died before the call
                    os._exit(1)
                return
        except (OSError, AttributeError):
            pass
        import threading

        def watch():
            while os.getppid() == parent:
                time.sleep(0.5)
            os._exit(1)

        threading.Thread(target=watch, daemon=True).start()

    @staticmethod
    def _serve(nlpsol, conn, parent=None):
        if parent is not None:
            SolverWorker._die_with_parent(parent)
        while True:
            try:
                args = conn.recv()
            except EOFError:
                return
            t0 = time.perf_counter()
            sol = nlpsol(**args)
            dt = time.perf_counter() - t0
            st = nlpsol.stats()
            keep = {k: st[k] for k in ("return_status", "success", "iter_count", "t_wall_total") if k in st}
            conn.send((np.asarray(sol["x"]).ravel(), keep, dt))

    def _start(self) -> None:
        ctx = mp.get_context("fork")
        parent, child = ctx.Pipe(duplex=True)
        proc = ctx.Process(target=SolverWorker._serve, args=(self.nlpsol, child, os.getpid()), daemon=True)
        proc.start()
        child.close()
        self._proc, self._conn = proc, parent

    @staticmethod
    def _stop_process(state: dict) -> None:
        proc, conn = state.get("_proc"), state.get("_conn")
        if conn is not None:
            conn.close()
        if proc is not None:
            if proc.is_alive():
                proc.kill()
            proc.join()
        state["_proc"] = state["_conn"] = None

    def stop(self) -> None:
        """Stop the child (a later :meth:`solve` forks a new one)."""
        SolverWorker._stop_process(self.__dict__)

    def solve(self, args: dict, timeout: float):
        """``(x, stats, solve_time)``, or ``None`` if the solver did not return within ``timeout``
        seconds or its process died."""
        if self._proc is None or not self._proc.is_alive():
            self.stop()
            self._start()
        try:
            self._conn.send(args)
            if self._conn.poll(timeout):
                return self._conn.recv()
        except (EOFError, OSError):
            pass
        self.stop()
        return None


def _boundary_speed_problem(problem: OCProblem) -> str:
    """A message when a fixed boundary rotor speed lies outside the rotor-speed bounds, else ``""``
    (a bounded or free one is only the guess there)."""
    for label, b in (("initial", problem.initial), ("final", problem.final)):
        lo, hi = problem.speed_min, problem.speed_max
        loose = problem.boundary_bounds(label)
        fixed = np.array([name not in loose for name in problem.plant.rotor_names], dtype=bool)
        if np.any(fixed & (b.speeds < lo - 1e-12)) or np.any(fixed & (b.speeds > hi + 1e-12)):
            return (f"infeasible: the {label} rotor speeds {np.round(b.speeds, 4).tolist()} rad/s lie "
                    f"outside the bounds [{lo.min():g}, {hi.max():g}] rad/s (e.g. ω_max below the "
                    f"hover speed {problem.plant.hover_speeds(bounded=False).max():.4f} rad/s): no plan exists")
    return ""


def plan(problem: OCProblem, N: int = 50, transcription: str = "shooting", solver: str = "ipopt",
         guess: Guess | None = None, **kwargs) -> PlanResult:
    """Build a :class:`Planner` for ``problem`` and solve it once (convenience)."""
    planner = Planner(problem.plant, N, transcription, solver, problem.objective, **kwargs)
    return planner.solve(problem, guess)
