"""The demonstrations of the whole-vehicle pipeline, one function per request, for the benchmark
(``benchmarks/bench_demos.py``), the tests and the documentation.

Each :class:`Demo` names a vehicle and a request and builds its :class:`~optimal_control.problem.OCProblem`
on the vehicle's plant (:func:`optimal_control.plant.load_plant`); ``expect`` says whether a plan
should exist (``"plan"``) or the request must come back infeasible with a reason
(``"infeasible"``: the problem is refused, or the solver reports it).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from .plant import load_plant
from .problem import OCProblem
from . import targets


@dataclass(frozen=True)
class Demo:
    """A named request: ``build(N)`` → ``(plant, problem)``; ``command`` is the same request as a
    ``mavpin plan`` command line (without ``--intervals``)."""

    name: str
    vehicle: str
    request: str
    build: Callable = field(repr=False)
    expect: str = "plan"
    objective: str = "min_torque"
    command: str = ""
    steps: int | None = None  # integrator steps per interval (None: the integrator's default)


def _tilt_sideways(vehicle):
    def build():
        plant = load_plant(vehicle)
        return plant, OCProblem.point_to_point(plant, (0.0, 3.0, 0.0), 0.0, duration=3.0, hold_level=True)
    return build


def _tilt_pitch(vehicle):
    def build():
        plant = load_plant(vehicle)
        final = targets.static_hover(plant, (0.0, 0.0, 0.0), 0.0, 15.0)  # ProblemError if impossible
        return plant, OCProblem.between(plant, targets.static_hover(plant), final, duration=2.0)
    return build


def _arm_reach():
    plant = load_plant("quad_arm")
    final = targets.frame_target(plant, "arm_link2", (1.0, 0.0, -0.5), offset=(0.0, 0.0, -0.15))
    return plant, OCProblem.between(plant, targets.static_hover(plant), final, duration=3.0)


def _failed(vehicle):
    def build():
        plant = load_plant(vehicle, failed_rotors=["rotor1"])
        return plant, OCProblem.point_to_point(plant, (5.0, 5.0, 3.0), 0.0, duration=5.0)
    return build


HEXTILT_BODY_RATE = 1.0  # rad/s, see _hextilt_posture
HEXTILT_JOINT_RATE = 1.0  # rad/s


def _hextilt_posture(max_body_rate: float | None = HEXTILT_BODY_RATE,
                     max_joint_rate: float | None = HEXTILT_JOINT_RATE):
    """The hextilt's body is light (I_zz = 0.003 kg·m², less than the arm's 0.009 kg·m² about
    the same axis): unbounded, the plans yaw it at up to 17 rad/s, where one integration step per
    interval is too coarse and its error passes for thrust (IPOPT then wanders for 500 iterations).
    Body and joint rates bounded to 1 rad/s (a servo's rate; the URDF's 10000 rad/s is a placeholder)."""
    def build():
        plant = load_plant("hextilt_flying_arm_5")
        target = [0.6, -0.8, 0.5, 0.0, 0.3]
        return plant, OCProblem.point_to_point(plant, (2.0, 1.0, 1.0), 30.0, duration=4.0, target_joints=target,
                                               max_body_rate=max_body_rate, max_joint_rate=max_joint_rate)
    return build


def _transition(reverse: bool, speed: float = 12.0, duration: float = 8.0):
    """Hover ↔ trimmed level flight at ``speed`` along ``x_s`` in ``duration``: minimum electrical
    energy (the vehicle has motors on its rotors and wing hinges), the wings' stall rows, the final
    position free along the flight path (its ``x``; the given one is the first guess)."""
    def build():
        plant = load_plant("quad_tilt_wing")
        far = (speed * duration / 2, 0.0, 0.0)
        hover = OCProblem.point_to_point(plant, far, 0.0, duration=duration)  # as `mavpin plan`: joints at 0
        if reverse:
            start, end = targets.trimmed_flight(plant, speed, (0.0, 0.0, 0.0)), hover.final
        else:
            start, end = hover.initial, targets.trimmed_flight(plant, speed, far)
        return plant, OCProblem.between(plant, start, end, duration=duration, objective="min_energy",
                                        final_free=("x",), wing_stall_limits=True)
    return build


TILT_WING_TRANSIT_M = 56.7
"""Distance [m] the tilt-wing transition's optimum covers in its 8 s (final ``x`` free): 56.74 m at
N = 50 with the momentum rotors (benchmarks/results/bench_demos_tiltwing_comparison.txt; 93.2 m
with the static rotors of benchmarks/results/tiltwing_research.md). The quadrotor of the
comparison covers the same."""


def _quad_x_same_transit(speed: float = 12.0, duration: float = 8.0):
    """``quad_x`` from hover to level flight at ``speed`` over the tilt-wing transition's distance
    in the same time, minimum rotor shaft energy (quad_x has no motor data, so its electrical
    energy is not defined; the benchmark reports the shaft energy of both plans). Two integrator
    steps per interval: at one, the open-loop replay (pitched at up to 17 m/s, open-loop unstable)
    amplifies interval defects of 1.5e−4 m into a 6.9e−3 m miss at N = 50."""
    plant = load_plant("quad_x")
    end = targets.trimmed_flight(plant, speed, (TILT_WING_TRANSIT_M, 0.0, 0.0))
    start = OCProblem.point_to_point(plant, (0.0, 0.0, 0.0), 0.0, duration=duration).initial
    return plant, OCProblem.between(plant, start, end, duration=duration, objective="min_power")


def _transit(drag: bool, distance: float = 200.0, duration: float = 20.0, stall: bool = False):
    def build():
        plant = load_plant("quad_fixed_wing", drag=drag)
        return plant, OCProblem.point_to_point(plant, (distance, 0.0, 0.0), 0.0, duration=duration,
                                               objective="min_power", wing_stall_limits=stall and drag)
    return build


def _cruise(drag: bool, speed: float = 10.0, distance: float = 200.0, duration: float = 20.0):
    """From trimmed level flight at ``speed`` to the same trim ``distance`` further on, the
    distance fixed. Hover to hover the winged plans pitch by ±30–50° and diverge open loop at
    1.0–1.4 /s (benchmarks/results/demos_research.md); between trims the optimum is the cruise."""
    def build():
        plant = load_plant("quad_fixed_wing", drag=drag)
        start = targets.trimmed_flight(plant, speed, (0.0, 0.0, 0.0))
        end = targets.trimmed_flight(plant, speed, (distance, 0.0, 0.0))
        return plant, OCProblem.between(plant, start, end, duration=duration, objective="min_power")
    return build


DEMOS = (
    Demo("tiltrotor-sideways", "tiltrotor", "3 m sideways at level attitude in 3 s", _tilt_sideways("tiltrotor"),
         command="mavpin plan tiltrotor --to 0 3 0 --yaw 0 --duration 3 --level"),
    Demo("tiltrotor-pitch", "tiltrotor", "from level hover to a 15° pitched hover in 2 s (joints solved)",
         _tilt_pitch("tiltrotor"), command="mavpin plan tiltrotor --to 0 0 0 --yaw 0 --pitch 15 --duration 2"),
    Demo("phantom2-sideways", "phantom2", "the same sideways request", _tilt_sideways("phantom2"),
         expect="infeasible", command="mavpin plan phantom2 --to 0 3 0 --yaw 0 --duration 3 --level"),
    Demo("phantom2-pitch", "phantom2", "the same pitched hover", _tilt_pitch("phantom2"), expect="infeasible",
         command="mavpin plan phantom2 --to 0 0 0 --yaw 0 --pitch 15 --duration 2"),
    Demo("tilt-wing-transition", "quad_tilt_wing", "hover → trimmed level flight at 12 m/s in 8 s, stall limits",
         _transition(False), objective="min_energy", steps=3,
         command="mavpin plan quad_tilt_wing --to 48 0 0 --yaw 0 --to-speed 12 --duration 8 --stall-limits "
                 "--objective min_energy --steps 3"),
    Demo("tilt-wing-back", "quad_tilt_wing", "trimmed level flight at 12 m/s → hover in 8 s, stall limits",
         _transition(True), objective="min_energy", steps=3,
         command="mavpin plan quad_tilt_wing --from-speed 12 --to 48 0 0 --yaw 0 --duration 8 --stall-limits "
                 "--objective min_energy --steps 3"),
    Demo("quad_x-same-transit", "quad_x", f"hover → level flight at 12 m/s over the tilt-wing transition's "
         f"{TILT_WING_TRANSIT_M:g} m in 8 s, minimum rotor energy (the comparison of demonstration 2)",
         _quad_x_same_transit, objective="min_power", steps=2,
         command=f"mavpin plan quad_x --to {TILT_WING_TRANSIT_M:g} 0 0 --yaw 0 --to-speed 12 --fix-x --duration 8 "
                 "--objective min_power --steps 2"),
    # solves at N = 100 (static rotors: 198 iterations, 639.6 J; momentum rotors: 431, 701.8 J) but does
    # not verify open loop: open-loop gain 6.3e8 (growth 1.0 /s) against interval defects of 7.8e-5 m;
    # flown closed loop by the MPC it ends 8.3e-5 m off (benchmarks/results/demos_research.md)
    Demo("fixed-wing-transit", "quad_fixed_wing", "200 m in 20 s, minimum rotor energy", _transit(True),
         objective="min_power", steps=3,
         command="mavpin plan quad_fixed_wing --to 200 0 0 --yaw 0 --duration 20 --objective min_power "
                 "--steps 3"),
    Demo("fixed-wing-transit-no-wing", "quad_fixed_wing", "the same without wing aerodynamics", _transit(False),
         objective="min_power", steps=3),
    Demo("fixed-wing-cruise", "quad_fixed_wing", "trimmed 10 m/s to the same trim 200 m on, in 20 s, minimum "
         "rotor energy", _cruise(True), objective="min_power", steps=3,
         command="mavpin plan quad_fixed_wing --from-speed 10 --to-speed 10 --fix-x --to 200 0 0 --yaw 0 "
                 "--duration 20 --objective min_power --steps 3"),
    Demo("fixed-wing-cruise-no-wing", "quad_fixed_wing", "the same without wing aerodynamics", _cruise(False),
         objective="min_power", steps=3),
    Demo("fixed-wing-dash", "quad_fixed_wing", "hover to hover 50 m in 5 s, stall limits, minimum rotor energy",
         _transit(True, 50.0, 5.0, stall=True), objective="min_power", steps=6,
         command="mavpin plan quad_fixed_wing --to 50 0 0 --yaw 0 --duration 5 --stall-limits "
                 "--objective min_power --steps 6"),
    Demo("fixed-wing-dash-no-wing", "quad_fixed_wing", "the same without wing aerodynamics",
         _transit(False, 50.0, 5.0), objective="min_power", steps=6),
    Demo("arm-reach", "quad_arm", "arm tip 1 m ahead and 0.5 m below the start, body at rest", _arm_reach,
         command="mavpin plan quad_arm --frame arm_link2 --frame-offset 0 0 -0.15 --to 1 0 -0.5 --yaw 0 "
                 "--duration 3"),
    Demo("hexarotor-failed", "hexarotor", "rotor1 failed, to (5, 5, 3) in 5 s", _failed("hexarotor"),
         command="mavpin plan hexarotor --fail-rotor rotor1 --to 5 5 3 --yaw 0"),
    Demo("octorotor-failed", "octorotor", "rotor1 failed, to (5, 5, 3) in 5 s", _failed("octorotor"),
         command="mavpin plan octorotor --fail-rotor rotor1 --to 5 5 3 --yaw 0"),
    Demo("quad_x-failed", "quad_x", "rotor1 failed, to (5, 5, 3)", _failed("quad_x"), expect="infeasible",
         command="mavpin plan quad_x --fail-rotor rotor1 --to 5 5 3 --yaw 0"),
    Demo("hextilt-arm-posture", "hextilt_flying_arm_5", "to (2, 1, 1), yaw 30°, arm to a new posture in 4 s",
         _hextilt_posture(),
         command="mavpin plan hextilt_flying_arm_5 --to 2 1 1 --yaw 30 --duration 4 "
                 "--joints-target 0.6 -0.8 0.5 0 0.3 --max-body-rate 1 --max-joint-rate 1"),
)


def demo(name: str) -> Demo:
    for d in DEMOS:
        if d.name == name:
            return d
    raise KeyError(f"no demonstration {name!r}; choose from {[d.name for d in DEMOS]}")


__all__ = ["Demo", "DEMOS", "demo"]
