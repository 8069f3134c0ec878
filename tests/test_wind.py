"""Wind: constant or a user field f(p_world, t) -> (3,), numpy and CasADi, shape-checked."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from mavpin.backend import ops
from mavpin.wind import Wind, as_wind


def test_constant_and_calm():
    w = as_wind([1.0, -2.0, 0.5])
    np.testing.assert_array_equal(w.at(np.zeros(3), 3.0), [1.0, -2.0, 0.5])
    assert w.is_constant and w.at().shape == (3,)
    np.testing.assert_array_equal(as_wind(None).at(), np.zeros(3))
    assert as_wind(w) is w
    sym = w.at(ca.SX.sym("p", 3))
    assert isinstance(sym, ca.DM) and np.allclose(sym.full().ravel(), [1.0, -2.0, 0.5])


def shear(p, t):
    """A boundary-layer shear with a gust, written with the backend seam (numpy and CasADi)."""
    o = ops(p, t)
    return o.vec(2.0 * p[2] + o.sin(t), 0.5 * p[0], 0.0)


def test_field_numpy_and_casadi():
    w = as_wind(shear)
    p, t = np.array([1.0, 2.0, 3.0]), 0.4
    np.testing.assert_allclose(w.at(p, t), [6.0 + np.sin(0.4), 0.5, 0.0], rtol=1e-15)
    ps, ts = ca.SX.sym("p", 3), ca.SX.sym("t")
    f = ca.Function("w", [ps, ts], [w.at(ps, ts)])
    np.testing.assert_allclose(np.array(f(p, t)).ravel(), w.at(p, t), rtol=1e-15)


@pytest.mark.parametrize("bad, shape", [
    (lambda p, t: np.zeros(2), r"\(2,\)"),
    (lambda p, t: np.zeros((3, 3)), r"\(3, 3\)"),
    (lambda p, t: 1.0, r"\(\)"),
])
def test_wrong_shape_is_a_clear_error(bad, shape):
    with pytest.raises(ValueError, match=r"wind: .*returned an array of shape " + shape + r".*3-vector"):
        as_wind(bad).at(np.zeros(3), 0.0)


def test_other_bad_winds():
    with pytest.raises(ValueError, match="returned a CasADi value of shape"):
        as_wind(lambda p, t: ca.vertcat(p, p)).at(ca.SX.sym("p", 3), 0.0)
    with pytest.raises(ValueError, match="non-finite"):
        as_wind(lambda p, t: np.array([np.nan, 0, 0])).at(np.zeros(3))
    with pytest.raises(ValueError, match=r"returned 'east'"):
        as_wind(lambda p, t: "east").at(np.zeros(3))
    with pytest.raises(ValueError, match="constant wind must be a 3-vector"):
        as_wind([1.0, 2.0])
    with pytest.raises(ValueError, match="must be finite"):
        Wind.constant([np.inf, 0, 0])
    with pytest.raises(ValueError, match="depends on position, but no world position"):
        as_wind(shear).at(None, 0.0)


def test_numpy_array_of_symbols_is_accepted():
    """``np.array([p[2], 0, 0])`` holds CasADi entries when ``p`` is symbolic: made a column."""
    ps = ca.SX.sym("p", 3)
    w = as_wind(lambda p, t: np.array([p[2] * 2.0, 0.0, 1.0])).at(ps, 0.0)
    f = ca.Function("w", [ps], [w])
    np.testing.assert_allclose(np.array(f([1.0, 2.0, 3.0])).ravel(), [6.0, 0.0, 1.0])
    with pytest.raises(ValueError, match=r"returned a CasADi value of shape \(2, 1\)"):
        as_wind(lambda p, t: [p[0], p[1]]).at(ps, 0.0)
