"""Tabulated wing coefficients: PCHIP interpolant (numpy = CasADi), outside the table, bad tables."""
from __future__ import annotations

import math
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import mavpin.aero as aero_pkg
from mavpin.aero.coefficients import analytic_aero, analytic_coefficients
from mavpin.aero.table import CoefficientTable, TableRangeWarning, tabulate
from mavpin.aero.wing import wing_wrench
from mavpin.description.aero_table import read_table
from mavpin.description.types import TableAero, Wing

EXAMPLE = Path(aero_pkg.__file__).parent / "data" / "example_wing.csv"


def table(alpha, C, beta=None, outside="clamp", file="t.csv"):
    return TableAero(file, np.asarray(alpha, float), None if beta is None else np.asarray(beta, float),
                     np.asarray(C, float), outside)


def random_table(rng, n=9, nb=None, outside="clamp"):
    a = np.sort(rng.uniform(-1.2, 1.2, n))
    if nb is None:
        return table(a, rng.normal(size=(n, 6)), outside=outside)
    b = np.sort(rng.uniform(-0.6, 0.6, nb))
    return table(a, rng.normal(size=(n, nb, 6)), b, outside)


def casadi_of(t: CoefficientTable, two_d=False):
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TableRangeWarning)
        C = ca.vertcat(*t(a, b if two_d else 0.0))
    return ca.Function("C", [a, b], [C, ca.jacobian(C, ca.vertcat(a, b))])


def test_interpolant_passes_through_nodes_without_overshoot():
    rng = np.random.default_rng(0)
    for two_d in (False, True):
        tab = random_table(rng, nb=5 if two_d else None)
        t = CoefficientTable(tab)
        for i, a in enumerate(tab.alpha):
            if two_d:
                for j, b in enumerate(tab.beta):
                    np.testing.assert_allclose(t(a, b), tab.coefficients[i, j], atol=1e-14)
            else:
                np.testing.assert_allclose(t(a), tab.coefficients[i], atol=1e-14)
    # monotone data stay monotone and inside the data's range (no spurious stall peak)
    a = np.linspace(-0.5, 0.5, 11)
    CL = np.array([-1, -1, -0.99, -0.9, -0.5, 0, 0.5, 0.9, 0.99, 1, 1.0])
    t = CoefficientTable(table(a, np.column_stack([CL] + [np.zeros(11)] * 5)))
    xs = np.linspace(-0.5, 0.5, 2001)
    vals = np.array([t(x)[0] for x in xs])
    assert np.all(np.diff(vals) >= -1e-15) and vals.max() <= 1 + 1e-15 and vals.min() >= -1 - 1e-15


def test_numpy_equals_casadi_and_derivative_is_exact():
    rng = np.random.default_rng(1)
    for two_d in (False, True):
        for outside in ("clamp", "extrapolate"):
            tab = random_table(rng, nb=4 if two_d else None, outside=outside)
            t = CoefficientTable(tab)
            f = casadi_of(t, two_d)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TableRangeWarning)
                for _ in range(20):
                    a, b = rng.uniform(-1.6, 1.6), rng.uniform(-0.9, 0.9)
                    ref = np.array(t(a, b))
                    C, J = (np.array(o) for o in f(a, b))
                    np.testing.assert_allclose(C.ravel(), ref, atol=1e-13)
                    h = 1e-6  # derivative by central differences
                    fd_a = (np.array(t(a + h, b)) - np.array(t(a - h, b))) / (2 * h)
                    np.testing.assert_allclose(J[:, 0], fd_a, atol=1e-6 * (1 + np.abs(fd_a).max()))
                    if two_d:
                        fd_b = (np.array(t(a, b + h)) - np.array(t(a, b - h))) / (2 * h)
                        np.testing.assert_allclose(J[:, 1], fd_b, atol=1e-6 * (1 + np.abs(fd_b).max()))


def test_c1_at_interior_nodes():
    rng = np.random.default_rng(2)
    tab = random_table(rng, n=7, nb=4)
    f = casadi_of(CoefficientTable(tab), two_d=True)
    b = 0.5 * (tab.beta[1] + tab.beta[2])
    for a in tab.alpha[1:-1]:
        _, J1 = f(a - 1e-12, b)
        _, J2 = f(a + 1e-12, b)
        np.testing.assert_allclose(np.array(J1), np.array(J2), atol=1e-8)


def test_outside_clamp_and_extrapolate_say_so_once():
    a = np.array([-0.2, 0.0, 0.2])
    C = np.column_stack([[-1.0, 0.0, 1.0], [0.1, 0.0, 0.1]] + [np.zeros(3)] * 4)
    clamp = CoefficientTable(table(a, C, outside="clamp", file="clamp.csv"))
    extra = CoefficientTable(table(a, C, outside="extrapolate", file="extra.csv"))
    with pytest.warns(TableRangeWarning, match=r"clamp\.csv.*alpha = 0\.5.*held at the end values"):
        assert clamp(0.5)[0] == pytest.approx(1.0, abs=1e-15)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a second query outside does not warn again
        assert clamp(-0.7)[0] == pytest.approx(-1.0, abs=1e-15)
    slope = CoefficientTable(table(a, C)).d_alpha[-1, 0]
    with pytest.warns(TableRangeWarning, match=r"extra\.csv.*extrapolated linearly"):
        assert extra(0.5)[0] == pytest.approx(1.0 + 0.3 * slope, rel=1e-14)
    # symbolic use of a table that does not cover [−π, π]: said once when the expression is built
    fresh = CoefficientTable(table(a, C, outside="clamp", file="sym.csv"))
    with pytest.warns(TableRangeWarning, match=r"sym\.csv.*covers only alpha"):
        fresh(ca.SX.sym("a"))


def test_periodic_table_is_c1_across_180_degrees():
    t = CoefficientTable(read_table(EXAMPLE, "clamp", "<mavpin:table>", None, None))
    assert t.periodic and t.alpha_range == (-math.pi, math.pi)
    f = casadi_of(t)
    d = 1e-9
    C1, J1 = (np.array(o) for o in f(math.pi - d, 0.0))
    C2, J2 = (np.array(o) for o in f(-math.pi + d, 0.0))
    np.testing.assert_allclose(C1, C2, atol=1e-8)
    np.testing.assert_allclose(J1[:, 0], J2[:, 0], atol=1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a full-circle table never warns
        t(ca.SX.sym("a"))


def test_example_table_is_the_documented_analytic_sample():
    tab = read_table(EXAMPLE, "clamp", "<mavpin:table>", None, None)
    aero = analytic_aero(6.0, CD0=0.02, oswald=0.85, alpha_stall=0.30, blend_rate=30.0,
                         CD_plate=1.98, Cm_alpha=-0.1)
    np.testing.assert_allclose(tab.coefficients, tabulate(aero, 6.0, tab.alpha).coefficients,
                               rtol=1e-15, atol=1e-17)
    # between the nodes the interpolant follows the model (coarse 10° rows far from stall)
    t = CoefficientTable(tab)
    for a in np.deg2rad([-150.0, -95.0, -5.5, 0.3, 7.5, 45.0, 120.0]):
        ref = analytic_coefficients(aero, 6.0, a, 0.0, 0.0, 0.0, 0.0)
        np.testing.assert_allclose(t(a), ref, atol=0.02)


def test_table_wing_wrench_numpy_equals_casadi():
    tab = read_table(EXAMPLE, "clamp", "<mavpin:table>", None, None)
    wing = Wing("t", "link", 1, np.eye(4), 0.1, 0.13, 0.77, tab, 0)
    x = ca.SX.sym("V", 6)
    f = ca.Function("F", [x], [wing_wrench(wing, x, air_density=1.2)])
    rng = np.random.default_rng(3)
    for _ in range(20):
        V = rng.normal(size=6) * 6
        np.testing.assert_allclose(np.array(f(V)).ravel(), wing_wrench(wing, V, air_density=1.2),
                                   atol=1e-12)
    np.testing.assert_array_equal(np.array(f(np.zeros(6))).ravel(), np.zeros(6))


@pytest.mark.parametrize("change, message", [
    (dict(alpha=[0.0, 0.2, 0.1]), r"column alpha is not strictly increasing \(alpha\[1\] = 0\.2"),
    (dict(alpha=[0.0, 0.1, 0.1]), "column alpha is not strictly increasing"),
    (dict(alpha=[0.0, np.nan, 0.2]), "column alpha holds nan at index 1"),
    (dict(C=np.array([[0, 0, 0, 0, 0, 0], [0, np.nan, 0, 0, 0, 0], [0] * 6])),
     r"CD is nan at alpha = 0\.1 rad"),
    (dict(C=np.zeros((3, 5))), r"coefficients have shape \(3, 5\), expected \(3, 6\)"),
    (dict(alpha=[0.0]), "column alpha must hold at least two values"),
    (dict(outside="wrap"), "outside = 'wrap'"),
])
def test_bad_tables_are_rejected_with_a_clear_message(change, message):
    args = dict(alpha=[0.0, 0.1, 0.2], C=np.zeros((3, 6)), outside="clamp")
    args.update(change)
    if len(args["alpha"]) == 1:
        args["C"] = np.zeros((1, 6))
    with pytest.raises(ValueError, match=r"coefficient table bad\.csv: " + message):
        CoefficientTable(table(args["alpha"], args["C"], outside=args["outside"], file="bad.csv"))


def test_bad_beta_grid_is_rejected():
    with pytest.raises(ValueError, match="column beta is not strictly increasing"):
        CoefficientTable(table([0.0, 0.1], np.zeros((2, 2, 6)), beta=[0.1, -0.1], file="b.csv"))


def test_two_d_table_wing_uses_sideslip():
    """An (α, β) table: C_Y = −0.5 β at every α; the wing's side force follows β, numpy = CasADi."""
    a = np.linspace(-math.pi, math.pi, 13)
    b = np.linspace(-math.pi / 2, math.pi / 2, 7)
    C = np.zeros((13, 7, 6))
    C[:, :, 1] = 0.05
    C[:, :, 2] = -0.5 * b[None, :]
    wing = Wing("t2", "link", 1, np.eye(4), 0.1, 0.13, 0.77, table(a, C, b, file="ab.csv"), 0)
    V = 10.0
    for beta in (-0.3, 0.0, 0.2):
        v = [V * math.cos(beta), -V * math.sin(beta), 0.0]  # B&M β = asin(−v/V)
        F = wing_wrench(wing, np.concatenate([np.zeros(3), v]), air_density=1.2)
        q = 0.5 * 1.2 * 0.1 * V * V
        # side force C_Y q cos β along y_W (y-component −cos β), plus drag's y-component q C_D sin β
        expect = -0.5 * beta * q * math.cos(beta) * -math.cos(beta) + q * 0.05 * math.sin(beta)
        assert F[4] == pytest.approx(expect, rel=1e-9, abs=1e-12)
    x = ca.SX.sym("V", 6)
    f = ca.Function("F", [x], [wing_wrench(wing, x, air_density=1.2)])
    rng = np.random.default_rng(9)
    for _ in range(10):
        Vn = rng.normal(size=6) * 5
        np.testing.assert_allclose(np.array(f(Vn)).ravel(), wing_wrench(wing, Vn, air_density=1.2),
                                   atol=1e-12)
