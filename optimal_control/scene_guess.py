"""A scene-aware initial guess: a collision-free geometric path made dynamically consistent.

1. **Geometric path** (:func:`geometric_path`): through the via points in order (start, the
   problem's waypoints, each gate's centre approached and left along its normal, the target),
   each leg straight when it keeps ``clearance + buffer`` from every obstacle (checked every
   2 cm), else the shortest path on a grid of the scene's region (26-connected, Euclidean edge
   lengths, Dijkstra's algorithm of ``scipy.sparse.csgraph``; a cell is free when its centre keeps
   that distance; at most :data:`MAX_CELLS` cells, 0.1 m or coarser) followed by line-of-sight
   shortcutting.
2. **Smooth curve**: the polyline resampled every 5 cm, averaged over a window of about
   0.5 m (the end points kept), and interpolated by a cubic spline in arc length ``s``.
3. **Time law**: ``s(t) = L σ(t/tf)`` with the smoothstep ``σ`` of
   :func:`optimal_control.guess.reference_guess` (at rest at both ends), so
   ``ṗ = p'(s) ṡ``, ``p̈ = p''(s) ṡ² + p'(s) s̈``.
4. **Attitudes and rotor speeds**: the multirotor flatness map of
   :func:`optimal_control.guess.flat_guess` on that position history (other vehicles: the
   smooth attitudes of :func:`~optimal_control.guess.reference_guess` with the path's positions
   and velocities).

The times at which the curve reaches the via points are the waypoints' and gates' times when the
problem gives none. Positions in ``{s}`` [m], times [s].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .guess import Guess, flat_guess, reference_guess
from .scene import Scene

MAX_CELLS = 100_000
"""Most cells of the A* grid (its spacing grows with the region)."""
CHECK_STEP = 0.02
"""Spacing of the clearance checks along a straight leg [m]."""
BUFFER = 0.05
"""Extra clearance of the geometric path beyond the NLP's [m] (room for the smoothing)."""


class PathNotFound(ValueError):
    """No collision-free path through the via points within the scene's region."""


@dataclass(frozen=True)
class GeometricPath:
    """Polyline ``points`` (M, 3) [m] in ``{s}`` and the indices of the via points on it."""

    points: np.ndarray
    via_index: tuple
    method: str


def _clear(scene: Scene, P, need: float) -> np.ndarray:
    D = scene.distances(P)
    return np.all(D >= need, axis=1) if D.shape[1] else np.ones(len(P), dtype=bool)


def _segment_clear(scene: Scene, a, b, need: float) -> bool:
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / CHECK_STEP)) + 1)
    s = np.linspace(0.0, 1.0, n)[:, None]
    return bool(np.all(_clear(scene, a + s * (b - a), need)))


def default_region(scene: Scene, points) -> tuple[np.ndarray, np.ndarray]:
    """The scene's region, else the finite extents of its obstacles and gates and ``points``,
    grown by 2 m."""
    if scene.region is not None:
        return scene.region
    P = [np.atleast_2d(points)]
    for o in scene.obstacles:
        lo, hi = o.extent()
        P.append(np.clip(np.stack([lo, hi]), -1e3, 1e3) if np.all(np.isfinite([lo, hi])) else np.zeros((0, 3)))
    P += [g.center[None, :] for g in scene.gates]
    P = np.concatenate(P)
    return P.min(axis=0) - 2.0, P.max(axis=0) + 2.0


def _astar(scene: Scene, a, b, need: float, region) -> np.ndarray:
    lo, hi = (np.asarray(r, dtype=float) for r in region)
    span = hi - lo
    h = max(0.1, float((np.prod(span) / MAX_CELLS) ** (1 / 3)))
    shape = tuple(int(n) for n in np.maximum(np.ceil(span / h), 1).astype(int) + 1)
    axes = [lo[i] + h * np.arange(shape[i]) for i in range(3)]
    G = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    free = _clear(scene, G, need).reshape(shape)

    def cell(p):
        return tuple(int(v) for v in np.clip(np.round((p - lo) / h), 0, np.array(shape) - 1))

    def nearest_free(c):
        if free[c]:
            return c
        idx = np.argwhere(free)
        if not len(idx):
            raise PathNotFound("no cell of the scene's region keeps the clearance from every obstacle")
        return tuple(idx[np.argmin(np.linalg.norm(idx - np.array(c), axis=1))])

    s, g = nearest_free(cell(a)), nearest_free(cell(b))
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    # the graph of free cells, 26-connected, edge lengths [m]; shortest path by Dijkstra (C code)
    idx = np.arange(free.size).reshape(shape)
    rows, cols, lens = [], [], []
    for di, dj, dk in [(i, j, k) for i in (0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)
                       if (i, j, k) > (0, 0, 0)]:  # half of the 26 directions (the graph is undirected)
        sl_a = tuple(slice(max(0, -d), n - max(0, d)) for d, n in zip((di, dj, dk), shape))
        sl_b = tuple(slice(max(0, d), n - max(0, -d)) for d, n in zip((di, dj, dk), shape))
        ok = free[sl_a] & free[sl_b]
        rows.append(idx[sl_a][ok])
        cols.append(idx[sl_b][ok])
        lens.append(np.full(int(ok.sum()), h * np.sqrt(di * di + dj * dj + dk * dk)))
    r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(lens)
    graph = coo_matrix((w, (r, c)), shape=(free.size, free.size)).tocsr()
    si, gi = int(idx[s]), int(idx[g])
    dist, pred = dijkstra(graph, directed=False, indices=si, return_predecessors=True)
    if not np.isfinite(dist[gi]):
        raise PathNotFound("the grid search found no collision-free path between "
                           f"{np.round(a, 3).tolist()} and {np.round(b, 3).tolist()} m within the region "
                           f"{np.round(lo, 2).tolist()} to {np.round(hi, 2).tolist()} m")
    path, u = [], gi
    while u >= 0:
        path.append(lo + h * np.array(np.unravel_index(u, shape)))
        u = int(pred[u]) if u != si else -1
    return np.array([a, *path[::-1], b])


def _shortcut(scene: Scene, P, need: float) -> np.ndarray:
    out, i = [P[0]], 0
    while i < len(P) - 1:
        j = len(P) - 1
        while j > i + 1 and not _segment_clear(scene, P[i], P[j], need):
            j -= 1
        out.append(P[j])
        i = j
    return np.array(out)


def via_points(problem, clearance: float):
    """``(points, kinds)``: start, waypoints, per gate (before, centre, after), target; kinds
    ``"start"``, ``"waypoint i"``, ``"gate j"`` (centre), ``"gate-approach"``, ``"target"``."""
    scene = problem.scene or Scene()
    pts, kinds = [problem.initial.pose[:3, 3]], ["start"]
    for i, w in enumerate(problem.waypoints):
        pts.append(w.position)
        kinds.append(f"waypoint {i}")
    for j, g in enumerate(scene.gates):
        d = max(0.5, clearance)
        n = g.axes[0]
        pts += [g.center - d * n, g.center, g.center + d * n]
        kinds += ["gate-approach", f"gate {j}", "gate-approach"]
    pts.append(problem.final.pose[:3, 3])
    kinds.append("target")
    return [np.asarray(p, dtype=float) for p in pts], kinds


def geometric_path(problem, clearance: float) -> GeometricPath:
    """The collision-free polyline through the via points (module docstring, step 1)."""
    scene = problem.scene or Scene()
    pts, _ = via_points(problem, clearance)
    region = default_region(scene, np.array(pts))
    poly, via, method = [pts[0]], [0], "straight"
    for a, b in zip(pts[:-1], pts[1:]):
        leg = None
        for need in (clearance + BUFFER, clearance):
            if _segment_clear(scene, a, b, need):
                leg = np.array([a, b])
                break
        if leg is None:
            method = "grid"
            for need in (clearance + BUFFER, clearance):
                try:
                    leg = _shortcut(scene, _astar(scene, a, b, need, region), need)
                    break
                except PathNotFound:
                    if need == clearance:
                        raise
        poly += list(leg[1:])
        via.append(len(poly) - 1)
    return GeometricPath(np.array(poly), tuple(via), method)


def _smooth_curve(P, via_index):
    """Cubic spline ``p(s)`` in arc length of the polyline ``P`` resampled and averaged (step 2),
    its length and the arc lengths of the via points."""
    from scipy.interpolate import CubicSpline

    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    s_vert = np.concatenate([[0.0], np.cumsum(seg)])
    L = float(s_vert[-1])
    if L < 1e-9:
        raise PathNotFound("start and target coincide: nothing to plan a path for")
    n = max(int(np.ceil(L / 0.05)), 8) + 1
    s = np.linspace(0.0, L, n)
    Q = np.stack([np.interp(s, s_vert, P[:, i]) for i in range(3)], axis=1)
    w = max(1, int(round(0.25 / (L / (n - 1)))))
    for _ in range(2):  # a moving average twice, the end points kept
        pad = np.concatenate([np.repeat(Q[:1], w, 0), Q, np.repeat(Q[-1:], w, 0)])
        kern = np.ones(2 * w + 1) / (2 * w + 1)
        Q = np.stack([np.convolve(pad[:, i], kern, mode="valid") for i in range(3)], axis=1)
        Q[0], Q[-1] = P[0], P[-1]
    seg = np.linalg.norm(np.diff(Q, axis=0), axis=1)
    u = np.concatenate([[0.0], np.cumsum(seg)])
    keep = np.concatenate([[True], seg > 1e-9])
    u, Q = u[keep], Q[keep]
    step = max(1, len(u) // 200)
    idx = np.unique(np.concatenate([np.arange(0, len(u), step), [len(u) - 1]]))
    spline = CubicSpline(u[idx], Q[idx], axis=0, bc_type="clamped")
    s_via = np.interp(s_vert[list(via_index)], s_vert[[0, -1]], u[[0, -1]])  # scaled to the smooth length
    return spline, float(u[-1]), s_via


def scene_guess(problem, N: int, clearance: float, label: str = "scene") -> tuple[Guess, dict]:
    """``(guess, info)``: the scene-aware guess of ``problem`` at ``N + 1`` nodes (module
    docstring) and ``info``: ``via_times`` (the times the curve reaches the via points, by kind),
    ``path`` (the polyline), ``method``, ``length_m``."""
    from .guess import _smoothstep

    gp = geometric_path(problem, clearance)
    spline, L, s_via = _smooth_curve(gp.points, gp.via_index)
    tf = problem.duration
    t = np.linspace(0.0, tf, N + 1)
    sig, dsig = _smoothstep(t / tf)
    x = t / tf
    ddsig = 60 * x - 180 * x ** 2 + 120 * x ** 3
    s, sd, sdd = L * sig, L * dsig / tf, L * ddsig / tf ** 2
    P, dP, ddP = spline(s), spline(s, 1), spline(s, 2)
    Pd = dP * sd[:, None]
    Pdd = ddP * (sd ** 2)[:, None] + dP * sdd[:, None]
    P[0], P[-1] = problem.initial.pose[:3, 3], problem.final.pose[:3, 3]
    g = flat_guess(problem, N, label=label, positions=(P, Pd, Pdd))
    if g.label != label:  # not flat: smooth attitudes, the path's positions and velocities
        r = reference_guess(problem, N, label=label)
        poses, twists = r.poses.copy(), r.twists.copy()
        poses[1:N, :3, 3] = P[1:N]
        twists[1:N, 3:6] = np.einsum("kji,kj->ki", poses[1:N, :3, :3], Pd[1:N])
        g = Guess(r.times, poses, twists, r.speeds, label)
    _, kinds = via_points(problem, clearance)
    # time at which s(t) reaches each via point's arc length (σ is monotonic)
    fine = np.linspace(0.0, 1.0, 4001)
    sig_f, _ = _smoothstep(fine)
    times = {k: float(np.interp(sv / L, sig_f, fine) * tf) for k, sv in zip(kinds, s_via)}
    return g, {"via_times": times, "path": gp.points, "method": gp.method, "length_m": L}
