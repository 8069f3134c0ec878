"""Figures people can read (issue 14, part 3): every defect a new user met has a test here that
fails on the figures as they were (titles with ``np.float64(7.0)``, no legend for the dotted
replay, a 1e-12 axis for a flight in y = 0, 1e-13 hover noise filling the axes with an offset
tick label, "rotor 1..4", ``--plot X.png`` writing ``X_speeds.png/svg`` unasked and unreported),
and the plots users expect (attitude, joints, angle of attack, power and energy) are checked
against independent computations. The matplotlib Figure objects are inspected, not pixels."""
from __future__ import annotations

import numpy as np
import pytest

import mavpin
from mavpin import plotting
from mavpin.cli import main
from mavpin.simulate_plot import simulation_figure
from mavpin.simulation import hover_initial_condition, simulate


def cli(capsys, *args):
    try:
        code = main([str(a) for a in args])
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def _labels(ax) -> list[str]:
    leg = ax.get_legend()
    return [] if leg is None else [t.get_text() for t in leg.get_texts()]


def _span(ax, axis="y") -> float:
    lo, hi = getattr(ax, f"get_{axis}lim")()
    return hi - lo


def _tick_texts(axis) -> tuple[list[str], str]:
    """The tick labels and the offset text (``1e-9+8.0016e2``) the axis draws, formatted as
    drawing formats them (without rendering the figure)."""
    fmt = axis.get_major_formatter()
    labels = fmt.format_ticks(axis.get_majorticklocs())
    return labels, fmt.get_offset()


def _offset_texts(fig) -> list[str]:
    """Every axis's offset text."""
    return [_tick_texts(axis)[1] for ax in fig.axes
            for axis in (ax.xaxis, ax.yaxis, getattr(ax, "zaxis", None)) if axis is not None]


@pytest.fixture(scope="module")
def plan_y0():
    """A small phantom2 plan in the plane y = 0 (yaw 0), N = 10, interpreted."""
    from optimal_control import OCProblem, Planner, load_plant
    from optimal_control.guess import flat_guess

    plant = load_plant("phantom2")
    problem = OCProblem.point_to_point(plant, (1.0, 0.0, 0.5), 0.0, duration=2.0)
    r = Planner(plant, 10, "shooting", "ipopt", compiled=False).solve(problem, guess=flat_guess(problem, 10))
    assert r.success and r.replay is not None, r.summary()
    assert np.ptp(r.positions[:, 1]) < 1e-3  # the flight stays within a millimetre of y = 0
    return r


@pytest.fixture(scope="module")
def plan_fig(plan_y0):
    """:func:`optimal_control.plots.plan_figure` of :func:`plan_y0`, made once."""
    from optimal_control import plots

    fig = plots.plan_figure(plan_y0)
    yield fig
    plotting.pyplot().close(fig)


@pytest.fixture(scope="module")
def hover():
    veh = mavpin.load_vehicle("phantom2", rotors="lumped")
    ic = hover_initial_condition(veh)
    return veh, simulate(veh, 0.5, speeds=ic["speeds"], dt=0.01)


# -- titles -----------------------------------------------------------------------------------
def test_titles_print_plain_numbers(plan_y0, plan_fig):
    from optimal_control import plots

    title = plots.plan_title("phantom2", np.array([7.0, 0.0, 5.0]), np.float64(90.0))
    assert title == "phantom2: plan to (7, 0, 5) m, yaw 90°"
    title = plots.plan_title("phantom2", np.array([0.9999999998, -3e-13, 5.0]), np.float64(-1e-15))
    assert title == "phantom2: plan to (1, 0, 5) m, yaw 0°"
    text = plan_fig.get_suptitle()
    assert "np.float64" not in text and text == "phantom2: plan to (1, 0, 0.5) m, yaw 0°"
    fig = plots.speeds_figure([plan_y0])
    assert fig.axes[0].get_title() == "to (1, 0, 0.5) m"
    plotting.pyplot().close(fig)


# -- legends ----------------------------------------------------------------------------------
def test_the_dotted_replay_is_named_in_the_legend(plan_y0, plan_fig):
    from optimal_control import plots

    fig = plots.paths_figure([plan_y0], "paths")
    ax = fig.axes[0]
    assert plotting.REPLAY_LABEL in _labels(ax) and "to (1, 0, 0.5) m" in _labels(ax)
    dotted = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
    assert [ln.get_label() for ln in dotted] == [plotting.REPLAY_LABEL]
    plotting.pyplot().close(fig)
    assert plotting.REPLAY_LABEL in _labels(plan_fig.axes_3d)
    assert plotting.REPLAY_LABEL in _labels(plan_fig.panels["position"])


# -- axis spans and offsets -------------------------------------------------------------------
def test_a_flight_in_y_0_gets_a_metre_wide_axis_without_offset(plan_y0, plan_fig):
    from optimal_control import plots

    fig = plots.paths_figure([plan_y0])
    for f, ax in ((fig, fig.axes[0]), (plan_fig, plan_fig.axes_3d)):
        for axis in "xyz":
            assert _span(ax, axis) >= plotting.MIN_SPAN["position"] - 1e-12, axis
        assert set(_offset_texts(f)) == {""}
    plotting.pyplot().close(fig)


def test_hover_noise_is_drawn_flat_with_plain_tick_labels(hover):
    veh, run = hover
    assert np.ptp(run.q[:, :3]) < 1e-9 and np.ptp(run.rotor_speeds) < 1e-6  # numerical noise only
    fig = simulation_figure(run, veh)
    p = fig.panels
    assert _span(p["position"]) >= plotting.MIN_SPAN["position"]
    assert _span(p["attitude"]) >= plotting.MIN_SPAN["attitude"]
    assert _span(p["angular_rate"]) >= plotting.MIN_SPAN["angular_rate"]
    assert _span(p["rotor_speed"]) >= plotting.MIN_SPAN["rotor_speed"]
    assert set(_offset_texts(fig)) == {""}  # no '1e-9+8.001598848e2'
    labels, _ = _tick_texts(p["rotor_speed"].yaxis)
    assert labels and not any("e" in s for s in labels)
    plotting.pyplot().close(fig)


# -- names ------------------------------------------------------------------------------------
def test_rotors_are_labelled_by_their_names(plan_y0, plan_fig, hover):
    from optimal_control import plots

    names = tuple(plan_y0.plant.rotor_names)
    fig = plots.speeds_figure([plan_y0])
    assert tuple(ln.get_label() for ln in fig.axes[0].get_lines()) == names
    plotting.pyplot().close(fig)
    assert tuple(_labels(plan_fig.panels["rotor_speed"])) == names
    veh, run = hover
    fig = simulation_figure(run, veh)
    assert tuple(_labels(fig.panels["rotor_speed"])) == tuple(r.name for r in veh.rotors)
    plotting.pyplot().close(fig)


# -- written files ----------------------------------------------------------------------------
def test_plan_plot_writes_the_one_file_asked_and_prints_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MAVPIN_OCP_INTERPRETED", "1")
    out = tmp_path / "p.png"
    code, stdout, _ = cli(capsys, "plan", "phantom2", "--to", 1, 0, 0.5, "--yaw", 0, "--duration", 2,
                          "--intervals", 10, "--plot", out)
    assert code == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.png"]  # no p_speeds.png / .svg
    assert f"wrote {out}\n" in stdout and out.read_bytes()[:4] == b"\x89PNG"


def test_plan_refuses_a_plot_type_before_solving(tmp_path, capsys):
    code, _, err = cli(capsys, "plan", "phantom2", "--plot", tmp_path / "p.xyz")
    assert code == 2 and "unsupported file type '.xyz'" in err and len(err.strip().splitlines()) == 1


def test_simulate_plot_writes_one_file_and_reports_it(tmp_path, capsys):
    out = tmp_path / "s.svg"
    code, stdout, _ = cli(capsys, "simulate", "phantom2", "--rotors", "lumped", "--duration", 0.2,
                          "--plot", out)
    assert code == 0 and sorted(p.name for p in tmp_path.iterdir()) == ["s.svg"]
    assert f"wrote plot        {out}" in stdout and out.read_text(encoding="utf-8").lstrip().startswith("<?xml")


def test_reproduce_lists_every_file_it_wrote(tmp_path):
    import time

    from optimal_control.cli.reproduce import written_since

    (tmp_path / "old.md").write_text("before")
    old = time.time() - 60
    import os

    os.utime(tmp_path / "old.md", (old, old))
    started = time.time()
    for name in ("table.md", "fig4_1_yaw90.png", "fig4_1_yaw90.svg"):
        (tmp_path / name).write_text("x")
    assert [p.name for p in written_since(tmp_path, started)] == ["fig4_1_yaw90.png", "fig4_1_yaw90.svg",
                                                                  "table.md"]


# -- the plots users expect -------------------------------------------------------------------
def test_attitude_is_roll_pitch_yaw_zyx():
    from mavpin.state import rotation_to_quaternion

    def rot(axis, a):
        c, s = np.cos(a), np.sin(a)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        R = np.eye(3)
        R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
        return R

    rng = np.random.default_rng(14)
    for _ in range(20):
        phi, theta, psi = rng.uniform(-1.4, 1.4, 3)
        q = np.zeros(7)
        q[3:7] = rotation_to_quaternion(rot(2, psi) @ rot(1, theta) @ rot(0, phi))
        np.testing.assert_allclose(plotting.attitude_zyx(q[None])[0], (phi, theta, psi), atol=1e-12)
    # yaw unwrapped across ±π
    yaws = np.linspace(3.0, 3.3, 5)
    qs = np.zeros((5, 7))
    qs[:, 3:7] = [rotation_to_quaternion(rot(2, y)) for y in yaws]
    np.testing.assert_allclose(plotting.attitude_zyx(qs)[:, 2], yaws, atol=1e-12)


def test_joint_angles_of_a_tiltrotor_are_plotted_by_name():
    veh = mavpin.load_vehicle("tiltrotor", rotors="lumped")
    ic = hover_initial_condition(veh)
    run = simulate(veh, 0.1, speeds=ic["speeds"], dt=0.01)
    fig = simulation_figure(run, veh)
    names = tuple(j.name for j in veh.joints if j.role != "rotor")
    assert names and tuple(_labels(fig.panels["joint"])) == names
    assert "deg" in fig.panels["joint"].get_ylabel()
    assert "attitude" in fig.panels and tuple(_labels(fig.panels["attitude"])) == ("roll φ", "pitch θ", "yaw ψ")
    plotting.pyplot().close(fig)
    # rotor joints of a rotor-bodies model are not joint angles
    bodies = mavpin.load_vehicle("phantom2", rotors="bodies")
    assert plotting.joint_series(simulate(bodies, 0.02, dt=0.01).trajectory, bodies) == []


def test_wing_angle_of_attack_is_the_air_velocity_angle_in_the_wing_frame():
    import pinocchio as pin

    veh = mavpin.load_vehicle("quad_fixed_wing", rotors="lumped")
    assert veh.wings
    rng = np.random.default_rng(3)
    K = 4
    q = np.tile(pin.neutral(veh.model), (K, 1))
    q[:, 3:7] = [pin.Quaternion(pin.exp3(rng.normal(scale=0.2, size=3))).coeffs() for _ in range(K)]
    v = np.zeros((K, veh.model.nv))
    v[:, 0:3] = rng.normal(scale=5.0, size=(K, 3)) + [12.0, 0.0, 0.0]
    wind = np.array([1.0, -2.0, 0.5])
    alpha = plotting.angles_of_attack(veh, np.zeros(K), q, v, wind)
    data = veh.model.createData()
    for wing in veh.wings:
        for k in range(K):
            pin.framesForwardKinematics(veh.model, data, q[k])
            R_sb = data.oMi[1].rotation
            R_bw = (data.oMi[1].inverse() * data.oMf[wing.frame_id]).rotation
            air_b = v[k, 0:3] - R_sb.T @ wind  # no rotation: every point moves with v_b
            u, _, w = R_bw.T @ air_b
            assert alpha[wing.name][k] == pytest.approx(np.arctan2(-w, u), abs=1e-12)
    sim = simulate(veh, 0.05, speeds=hover_initial_condition(veh)["speeds"], dt=0.01)
    fig = simulation_figure(sim, veh)
    assert tuple(_labels(fig.panels["alpha"])) == tuple(w.name for w in veh.wings)
    plotting.pyplot().close(fig)


def test_power_of_a_trajectory_is_the_simulation_s_own(hover):
    """The plan figures compute shaft and electrical power from a trajectory; on a simulated
    hover that must be what the simulation recorded (τ·θ̇ with the motor balancing the drag
    torque, u·i of eq. 3.1.22)."""
    veh, run = hover
    names, mech, elec = plotting.actuator_power(run.trajectory, veh)
    assert names == tuple(run.actuator_names)
    np.testing.assert_allclose(mech, run.mechanical_power, rtol=1e-12)
    np.testing.assert_allclose(elec, run.electrical_power, rtol=1e-12)
    assert np.all(np.isfinite(elec)) and np.all(elec > mech)  # copper loss
    e = plotting.cumulative_energy(run.t, mech.sum(axis=1))
    assert e[0] == 0.0 and e[-1] == pytest.approx(mech.sum(axis=1).mean() * run.t[-1], rel=1e-9)
    fig = simulation_figure(run, veh)
    assert {"total shaft τ·θ̇", "total electrical u·i"} <= set(_labels(fig.panels["power"]))
    energy_line = fig.panels["energy"].get_lines()[0]
    assert energy_line.get_ydata()[-1] == pytest.approx(e[-1], rel=1e-12)
    plotting.pyplot().close(fig)


def test_a_plan_figure_has_power_and_energy(plan_fig):
    fig = plan_fig
    assert list(fig.panels) == ["position", "attitude", "angular_rate", "rotor_speed", "power", "energy"]
    total = [ln for ln in fig.panels["power"].get_lines() if ln.get_label() == "total shaft τ·θ̇"][0]
    assert 20.0 < float(np.mean(total.get_ydata())) < 200.0  # tens of watts for a 1.3 kg quadrotor


def test_a_long_run_is_thinned_for_drawing_but_integrated_on_every_sample(hover, monkeypatch):
    veh, run = hover
    monkeypatch.setattr(plotting, "MAX_POINTS", 10)
    fig = simulation_figure(run, veh)
    total = run.mechanical_power.sum(axis=1)
    full = plotting.cumulative_energy(run.t, total)
    line = fig.panels["energy"].get_lines()[0]
    assert len(line.get_xdata()) <= 11 and line.get_xdata()[-1] == run.t[-1]
    assert line.get_ydata()[-1] == full[-1]  # the energy of every sample, not of the thinned ones
    assert len(fig.panels["position"].get_lines()[0].get_xdata()) == len(line.get_xdata())
    plotting.pyplot().close(fig)


def test_the_angle_of_attack_is_left_out_at_vanishing_airspeed():
    veh = mavpin.load_vehicle("quad_fixed_wing", rotors="lumped")
    run = simulate(veh, 0.04, speeds=hover_initial_condition(veh)["speeds"], dt=0.01)  # hover: no airspeed
    tr = run.trajectory
    alpha = plotting.angles_of_attack(veh, tr.t, tr.q, tr.v, min_airspeed=plotting.MIN_AIRSPEED_ALPHA)
    assert all(np.isnan(a).all() for a in alpha.values())
    moving = plotting.angles_of_attack(veh, tr.t, tr.q, tr.v, wind=[-5.0, 0.0, 0.0],
                                       min_airspeed=plotting.MIN_AIRSPEED_ALPHA)  # 5 m/s head wind
    assert all(np.isfinite(a).all() for a in moving.values())


def test_plan_plot_is_titled_by_where_the_plan_ends(plan_y0, plan_fig):
    """The title names the final node (the same as --to for a fixed end; a free or trimmed end
    is wherever the optimiser put it)."""
    from optimal_control import plots

    p = plan_y0.positions[-1]
    assert plan_fig.get_suptitle() == plots.plan_title("phantom2", p, 0.0)


@pytest.mark.parametrize("name", ["phantom2", "tiltrotor"])
def test_power_of_rotor_bodies_and_joints_is_the_simulation_s_own(name):
    """Rotor joints driven by their motor torque and tilt joints by theirs: τ·θ̇ and u·i from the
    trajectory equal what the simulation recorded, and the rotor speeds are its own."""
    veh = mavpin.load_vehicle(name, rotors="bodies")
    run = simulate(veh, 0.03, speeds=hover_initial_condition(veh)["speeds"], dt=0.01)
    names, mech, elec = plotting.actuator_power(run.trajectory, veh)
    assert names == tuple(run.actuator_names)
    np.testing.assert_allclose(mech, run.mechanical_power, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(elec, run.electrical_power, rtol=1e-12, atol=1e-12)
    rnames, speeds = plotting.rotor_speed_series(run.trajectory, veh)
    assert rnames == tuple(r.name for r in veh.rotors)
    np.testing.assert_allclose(speeds, run.rotor_speeds, rtol=1e-12)
