"""Reproduction of the thesis's quadrotor experiments (§4.3, Table 4.2, Fig. 4.1–4.4).

Cases: Phantom 2 of Table 4.1, horizon 5 s, 50 intervals, hover at the origin (identity
attitude, zero twist, hover rotor speeds) to hover at one of four positions with one of three
yaw angles. **Convention**: the thesis's final orientations ``Rot(z, π/2)``, ``Rot(z, π/4)``,
``Rot(z, 0)`` are read with the standard rotation (``docs/conventions.md``): yaw +90°, +45°, 0°.

:func:`reproduce` solves the 12 cases with every (transcription, solver) pair asked for,
replays every plan through Pinocchio, and writes ``table.md``/``table.json`` and the figures.
:func:`initial_guess_study` solves one case from many seeded initial guesses and groups the
optima (thesis §4.3.2).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .guess import perturbed_guesses
from .plant import load_plant
from .problem import OCProblem
from .replay import replay
from .result import PlanResult, _jsonable
from .solve import Planner

YAWS_DEG = (90.0, 45.0, 0.0)
YAW_LABELS = {90.0: "Rot(z, π/2)", 45.0: "Rot(z, π/4)", 0.0: "Rot(z, 0)"}
POSITIONS = ((7.0, 6.0, 5.0), (8.0, -9.0, 10.0), (-10.0, 10.0, 10.0), (-6.0, -7.0, 8.0))
# Table 4.2: (yaw deg, position) -> ("Change" %, calculation time s)
THESIS_TABLE_4_2 = {
    (90.0, POSITIONS[0]): (0.0368, 45.1), (90.0, POSITIONS[1]): (0.0386, 59.4),
    (90.0, POSITIONS[2]): (0.0351, 56.0), (90.0, POSITIONS[3]): (0.0566, 52.8),
    (45.0, POSITIONS[0]): (-0.0276, 27.4), (45.0, POSITIONS[1]): (-0.000855, 45.7),
    (45.0, POSITIONS[2]): (0.0362, 40.1), (45.0, POSITIONS[3]): (0.00332, 34.4),
    (0.0, POSITIONS[0]): (0.695, 60.6), (0.0, POSITIONS[1]): (0.124, 135.0),
    (0.0, POSITIONS[2]): (0.757, 117.7), (0.0, POSITIONS[3]): (0.674, 82.9),
}
THESIS_DURATION = 5.0
THESIS_N = 50
STUDY_CASE = (90.0, POSITIONS[0])  # the thesis does not name its §4.3.2 case; we take the first
# fatrop 1.1.8 can hang inside one iteration (its inertia-correction loop; seen at N = 20-30 on the
# yaw 90° and 45° cases, never at the thesis's N = 50); every case solves in under 1.2 s, so a solve
# still running after this many seconds is stopped and reported as ``fatrop_timeout``
FATROP_TIMEOUT_S = 10.0


@dataclass(frozen=True)
class Case:
    yaw_deg: float
    position: tuple

    @property
    def label(self) -> str:
        p = ", ".join(f"{c:g}" for c in self.position)
        return f"{YAW_LABELS[self.yaw_deg]} ({p})"

    @property
    def thesis(self) -> tuple[float, float]:
        return THESIS_TABLE_4_2[(self.yaw_deg, self.position)]

    def problem(self, plant=None, duration: float = THESIS_DURATION) -> OCProblem:
        plant = plant or load_plant("phantom2")
        return OCProblem.point_to_point(plant, self.position, self.yaw_deg, duration=duration)


def cases(numbers=None) -> list[Case]:
    """The 12 cases of Table 4.2, in the thesis's order; or those of ``numbers`` (1-based rows of
    the table, in the order given)."""
    every = [Case(y, p) for y in YAWS_DEG for p in POSITIONS]
    if numbers is None:
        return every
    bad = [n for n in numbers if not (isinstance(n, (int, np.integer)) and 1 <= n <= len(every))]
    if bad or not numbers or len(set(numbers)) != len(numbers):
        raise ValueError(f"case numbers are distinct rows 1-{len(every)} of Table 4.2, got {list(numbers)!r}")
    return [every[n - 1] for n in numbers]


def first_failure(failures: list[str]) -> str:
    """The first reason of :attr:`PlanResult.failures` and how many more there are."""
    return failures[0] + (f" (+{len(failures) - 1} more)" if len(failures) > 1 else "")


def verdict(r: PlanResult) -> str:
    """``"verified"`` or ``"NOT verified: <first reason>"``."""
    return "verified" if r.success else f"NOT verified: {first_failure(r.failures)}"


def solve_cases(configs, N: int = THESIS_N, progress=None, replay_substeps: int = 10,
                plant=None, numbers=None) -> dict[str, list[PlanResult]]:
    """Solve the cases (all 12, or the rows ``numbers`` of Table 4.2) for each
    ``(transcription, solver)`` in ``configs``; replay each plan."""
    plant = plant or load_plant("phantom2")
    chosen = cases(numbers)
    out: dict[str, list[PlanResult]] = {}
    for transcription, solver in configs:
        key = f"{transcription}/{solver}"
        planner = Planner(plant, N, transcription, solver, motor_limits=False,  # Table 4.1: no motors
                          fatrop_timeout=FATROP_TIMEOUT_S)
        res = []
        for i, case in enumerate(chosen):
            r = planner.solve(case.problem(plant), verify=False)
            replay(r, replay_substeps)  # success needs it (PlanResult.success)
            res.append(r)
            if progress:
                progress(f"[{key} {i + 1:2d}/{len(chosen)}] {case.label}: {r.status}, {r.iterations} it, "
                         f"{1e3 * r.plan_time:.1f} ms, J/J_hover={r.objective_ratio:.6f}, "
                         f"replay |Δp|={r.replay.position_error:.1e} m: {verdict(r)}")
        out[key] = res
    return out


def table_rows(results: dict[str, list[PlanResult]], numbers=None) -> list[dict]:
    rows = []
    for key, res in results.items():
        for case, r in zip(cases(numbers), res):
            change, t_thesis = case.thesis
            rows.append({
                "case": case.label, "yaw_deg": case.yaw_deg, "position_m": list(case.position),
                "config": key, "thesis_change_percent": change, "thesis_time_s": t_thesis,
                "time_ms": 1e3 * r.plan_time, "solver_wall_ms": 1e3 * r.solver_wall_time,
                "speedup_vs_thesis": t_thesis / r.plan_time if r.plan_time > 0 else None,
                "status": r.status, "success": r.success, "failures": r.failures, "iterations": r.iterations,
                "objective": r.objective, "objective_over_hover": r.objective_ratio,
                "max_constraint_violation": r.max_constraint_violation,
                "replay_position_error_m": r.replay.position_error if r.replay else None,
                "replay_rotation_error_rad": r.replay.rotation_error if r.replay else None,
                "replay_twist_error": r.replay.twist_error if r.replay else None,
                "replay_objective": r.replay.objective if r.replay else None,
            })
    return rows


def markdown_table(rows: list[dict]) -> str:
    head = ("| case | transcription/solver | thesis time [s] | our time [ms] | speed-up | solver status | "
            "verified plan | iter | objective [N²m²s] | J/J_hover | max viol. | replay Δp [m] | replay ΔR [rad] | "
            "replay ΔV |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['config']} | {r['thesis_time_s']:.1f} | {r['time_ms']:.1f} | "
            f"{r['speedup_vs_thesis']:.0f}× | {r['status']} | "
            f"{'NO: ' + first_failure(r['failures']) if r['failures'] else 'yes'} | {r['iterations']} | {r['objective']:.6e} | "
            f"{r['objective_over_hover']:.6f} | {r['max_constraint_violation']:.1e} | "
            f"{r['replay_position_error_m']:.1e} | {r['replay_rotation_error_rad']:.1e} | "
            f"{r['replay_twist_error']:.1e} |")
    note = ("\nYaw convention: standard Rot(z, ψ) (docs/conventions.md); the thesis's Rot(z, π/2), "
            "Rot(z, π/4), Rot(z, 0) are read as yaw +90°, +45°, 0°. Thesis times: MATLAB fmincon, "
            "Intel Core i7 870 (Table 4.2). Our time: time.perf_counter() around the solver call, plus "
            "making the initial guess (NLP built once beforehand; one solve each, default stage code: "
            "benchmarks/bench_ocp.py gives medians and the tuned code). J_hover: cost of hovering "
            "for 5 s. Verified plan: solver success, constraint violation within tolerance, and the "
            "Pinocchio replay reaching the final hover (1e-3 m, 1e-3 rad, 1e-3 m/s) within the limits; "
            "the splines transcription (the thesis's method) checks its dynamics at collocation points "
            "only, and its replay misses by metres at small N.\n")
    return head + "\n".join(lines) + "\n" + note


def initial_guess_study(count: int = 10, transcription: str = "shooting", solver: str = "ipopt",
                        N: int = THESIS_N, seed: int = 0, progress=None, tol_group: float = 1e-6,
                        max_iter: int = 500) -> dict:
    """Solve :data:`STUDY_CASE` from ``count`` seeded guesses; group the optima by objective.

    Two optima are the same when their objectives agree to ``tol_group`` (relative) and their
    terminal-free paths agree to 1 cm at every node.
    """
    plant = load_plant("phantom2")
    case = Case(*STUDY_CASE)
    problem = case.problem(plant)
    planner = Planner(plant, N, transcription, solver, max_iter=max_iter, motor_limits=False)
    runs = []
    for g in perturbed_guesses(problem, N, count, seed=seed):
        r = planner.solve(problem, g)
        runs.append((g.label, r))
        if progress:
            progress(f"[guess {len(runs):2d}/{count}] {g.label}: {r.status}, J/J_hover={r.objective_ratio:.6f}, "
                     f"{1e3 * r.plan_time:.1f} ms")
    groups: list[dict] = []
    for label, r in runs:
        if not r.success:
            continue
        for grp in groups:
            ref = grp["result"]
            if (abs(r.objective - ref.objective) <= tol_group * abs(ref.objective)
                    and np.max(np.linalg.norm(r.positions - ref.positions, axis=1)) < 1e-2):
                grp["guesses"].append(label)
                break
        else:
            groups.append({"result": r, "guesses": [label]})
    ok = [r for _, r in runs if r.success]
    objs = np.array([r.objective for r in ok]) if ok else np.array([np.nan])
    return {
        "case": case.label, "transcription": transcription, "solver": solver, "N": N, "seed": seed,
        "guesses": count, "converged": len(ok),
        "objective_min": float(np.min(objs)), "objective_max": float(np.max(objs)),
        "spread_percent": float(100 * (np.max(objs) - np.min(objs)) / np.min(objs)),
        "mean_time_ms": float(1e3 * np.mean([r.plan_time for _, r in runs])),
        "optima": [{"objective": g["result"].objective, "objective_over_hover": g["result"].objective_ratio,
                    "count": len(g["guesses"]), "guesses": g["guesses"]} for g in groups],
        "runs": [{"guess": lab, "status": r.status, "success": r.success, "objective": r.objective,
                  "iterations": r.iterations, "time_ms": 1e3 * r.plan_time} for lab, r in runs],
        "_results": runs, "_groups": groups,
    }


def rotor_bodies_comparison(case: Case | None = None, N: int = THESIS_N) -> dict:
    """Rigid plan (massless rotors, thesis) vs full-fidelity plan (rotor bodies, motor torques).

    Both minimise motor torque: ``Σ (κ θ̇²)²`` for the rigid model (thesis §4.1.1), ``Σ τ²`` with
    the rotor inertias and gyroscopic torques for the multibody model. Reports both costs, the
    largest distance between the two paths at the nodes [m], and the largest rotor-speed
    difference [rad/s].
    """
    case = case or cases()[0]
    plant = load_plant("phantom2")
    problem = case.problem(plant)
    rigid = Planner(plant, N, "shooting", "ipopt", motor_limits=False).solve(problem, verify=False)
    bodies = Planner(plant, N, "rotor-bodies", "ipopt").solve(problem, verify=False)
    replay(rigid)
    replay(bodies)
    return {
        "case": case.label, "N": N,
        "rigid": {"success": rigid.success, "status": rigid.status, "objective": rigid.objective,
                  "objective_over_hover": rigid.objective_ratio, "time_ms": 1e3 * rigid.plan_time},
        "rotor_bodies": {"success": bodies.success, "status": bodies.status, "objective": bodies.objective,
                         "objective_over_hover": bodies.objective_ratio, "time_ms": 1e3 * bodies.plan_time,
                         "replay": bodies.replay.as_dict()},
        "cost_increase_percent": 100 * (bodies.objective - rigid.objective) / rigid.objective,
        "max_path_difference_m": float(np.max(np.linalg.norm(bodies.positions - rigid.positions, axis=1))),
        "max_speed_difference_rad_s": float(np.max(np.abs(bodies.speeds - rigid.speeds))),
        "_results": (rigid, bodies),
    }


def reproduce(out: Path, configs=(("shooting", "ipopt"), ("shooting", "fatrop"), ("splines", "ipopt")),
              guesses: int = 10, progress=print, figures: bool = True, N: int = THESIS_N,
              numbers=None) -> dict:
    """Run the whole reproduction; write ``table.md``, ``table.json``, ``initial_guesses.json``
    and the figures into ``out``. Returns the JSON payload. ``N`` intervals (the thesis's 50 by
    default; fewer for a quick check — the thesis's numbers are for N = 50); ``numbers``: only
    these rows (1-based) of Table 4.2 (default all 12)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    chosen = cases(numbers)
    results = solve_cases(configs, N=N, progress=progress, numbers=numbers)
    rows = table_rows(results, numbers)
    md = markdown_table(rows)
    study = initial_guess_study(guesses, N=N, progress=progress)
    md += (f"\n## Initial-guess study ({study['case']}, {study['guesses']} guesses, "
           f"{study['transcription']}/{study['solver']})\n\n"
           f"converged: {study['converged']}/{study['guesses']}; objective spread "
           f"{study['spread_percent']:.3g} %; mean time {study['mean_time_ms']:.1f} ms "
           f"(thesis: 39.06 s mean, 1.25 % spread)\n\n| optimum | J/J_hover | guesses reaching it |\n|---|---|---|\n")
    for i, o in enumerate(study["optima"]):
        md += f"| {i + 1} | {o['objective_over_hover']:.6f} | {o['count']} ({'; '.join(o['guesses'])}) |\n"
    if progress:
        progress("full-fidelity comparison (rotor bodies) ...")
    comp = rotor_bodies_comparison(N=N)
    md += (f"\n## Rotor bodies vs massless rotors ({comp['case']}, N={comp['N']})\n\n"
           f"| model | status | minimum ∫Στ² [N²m²s] | J/J_hover | time [ms] |\n|---|---|---|---|---|\n"
           f"| massless rotors (thesis) | {comp['rigid']['status']} | {comp['rigid']['objective']:.6e} | "
           f"{comp['rigid']['objective_over_hover']:.6f} | {comp['rigid']['time_ms']:.0f} |\n"
           f"| rotor bodies, motor torques | {comp['rotor_bodies']['status']} | {comp['rotor_bodies']['objective']:.6e} | "
           f"{comp['rotor_bodies']['objective_over_hover']:.6f} | {comp['rotor_bodies']['time_ms']:.0f} |\n\n"
           f"cost increase {comp['cost_increase_percent']:.2f} %; paths differ by up to "
           f"{comp['max_path_difference_m']:.3f} m, rotor speeds by up to {comp['max_speed_difference_rad_s']:.1f} rad/s; "
           f"rotor-body plan replayed through Pinocchio's multibody ABA: |Δp| = "
           f"{comp['rotor_bodies']['replay']['position_error_m']:.1e} m, |ΔR| = "
           f"{comp['rotor_bodies']['replay']['rotation_error_rad']:.1e} rad\n")
    (out / "table.md").write_text(md, encoding="utf-8")
    payload = {"rows": rows, "initial_guess_study": {k: v for k, v in study.items() if not k.startswith("_")},
               "rotor_bodies_comparison": {k: v for k, v in comp.items() if not k.startswith("_")},
               "convention": "standard Rot(z, psi); thesis Rot(z, pi/2), Rot(z, pi/4), Rot(z, 0) = yaw +90, +45, 0 deg"}
    (out / "table.json").write_text(json.dumps(_jsonable(payload), indent=2), encoding="utf-8")
    if figures:
        from . import plots

        key = next(iter(results))
        for yaw in YAWS_DEG:
            sel = [r for c, r in zip(chosen, results[key]) if c.yaw_deg == yaw]
            if not sel:
                continue
            tag = {90.0: "fig4_1_yaw90", 45.0: "fig4_2_yaw45", 0.0: "fig4_3_yaw0"}[yaw]
            plots.save(plots.paths_figure(sel, f"Optimal paths, final orientation {YAW_LABELS[yaw]} ({key})"),
                       out / tag)
            plots.save(plots.speeds_figure(sel, f"Rotor speeds, final orientation {YAW_LABELS[yaw]}"),
                       out / f"{tag}_speeds")
        plots.save(plots.paths_figure([r for _, r in study["_results"] if r.success],
                                      f"Initial-guess study, {study['case']}"), out / "fig4_4_initial_guesses")
        if progress:
            progress(f"figures written to {out}")
    return payload

