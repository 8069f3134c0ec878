"""Drawing a scene: into a 3-D matplotlib axis (:func:`draw_scene`) and as the static shapes of a
3-D replay page (:func:`viewer_shapes`); world frame ``{s}``, ``z`` up, metres.

Obstacles are translucent grey (spheres and cylinders as surfaces, boxes by their faces,
half-spaces as a patch of their plane within the axis limits), gates orange rectangles with an
arrow along their direction of passage. The limits grow to show the obstacles near the path,
at most 2 m beyond it.
"""
from __future__ import annotations

import numpy as np

from .scene import Box, Cylinder, HalfSpace, Scene, Sphere

OBSTACLE_COLOR = (0.45, 0.45, 0.5)
GATE_COLOR = "tab:orange"


def _limits(ax, scene: Scene, pad: float = 2.0):
    lo = np.array([ax.get_xlim3d()[0], ax.get_ylim3d()[0], ax.get_zlim3d()[0]])
    hi = np.array([ax.get_xlim3d()[1], ax.get_ylim3d()[1], ax.get_zlim3d()[1]])
    cap_lo, cap_hi = lo - pad, hi + pad
    for o in scene.obstacles:
        a, b = o.extent()
        if np.all(np.isfinite(a)) and np.all(np.isfinite(b)):
            lo, hi = np.minimum(lo, np.maximum(a, cap_lo)), np.maximum(hi, np.minimum(b, cap_hi))
    for o in scene.obstacles:  # a floor or wall within reach is drawn at its place, inside the box
        if isinstance(o, HalfSpace):
            k = int(np.argmax(np.abs(o.normal)))
            if cap_lo[k] <= o.point[k] <= cap_hi[k]:
                lo[k], hi[k] = min(lo[k], o.point[k]), max(hi[k], o.point[k])
    for g in scene.gates:
        r = 0.5 * max(g.width, g.height)
        lo, hi = np.minimum(lo, g.center - r), np.maximum(hi, g.center + r)
    return lo, hi


def draw_scene(ax, scene: Scene) -> None:
    """Draw ``scene`` into the 3-D axis ``ax`` (module docstring)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    lo, hi = _limits(ax, scene)
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, np.pi, 12))
    for o in scene.obstacles:
        if isinstance(o, Sphere):
            c, r = o.center, o.radius
            ax.plot_surface(c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v),
                            c[2] + r * np.cos(v), color=OBSTACLE_COLOR, alpha=0.35, linewidth=0)
        elif isinstance(o, Cylinder):
            z0 = max(o.z_min, lo[2]) if np.isfinite(o.z_min) else lo[2]
            z1 = min(o.z_max, hi[2]) if np.isfinite(o.z_max) else hi[2]
            th, zz = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(z0, z1, 2))
            ax.plot_surface(o.center[0] + o.radius * np.cos(th), o.center[1] + o.radius * np.sin(th), zz,
                            color=OBSTACLE_COLOR, alpha=0.45, linewidth=0)
        elif isinstance(o, Box):
            h = 0.5 * o.size
            corners = np.array([[sx * h[0], sy * h[1], sz * h[2]] for sx in (-1, 1) for sy in (-1, 1)
                                for sz in (-1, 1)]) @ o.rotation.T + o.center
            faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
            ax.add_collection3d(Poly3DCollection([corners[f] for f in faces], facecolor=OBSTACLE_COLOR,
                                                 edgecolor=(0.3, 0.3, 0.35), linewidth=0.3, alpha=0.25))
        elif isinstance(o, HalfSpace):
            n = o.normal
            k = int(np.argmax(np.abs(n)))  # solve the plane for this coordinate
            i, j = [a for a in range(3) if a != k]
            quad = []
            for a, b in ((lo[i], lo[j]), (hi[i], lo[j]), (hi[i], hi[j]), (lo[i], hi[j])):
                p = np.zeros(3)
                p[i], p[j] = a, b
                p[k] = o.point[k] - (n[i] * (a - o.point[i]) + n[j] * (b - o.point[j])) / n[k]
                quad.append(p)
            ax.add_collection3d(Poly3DCollection([quad], facecolor=OBSTACLE_COLOR, alpha=0.12))
    for idx, g in enumerate(scene.gates):
        n, ew, eh = g.axes
        w, hh = 0.5 * g.width, 0.5 * g.height
        rect = np.array([g.center + sa * w * ew + sb * hh * eh for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))])
        ax.plot(rect[:, 0], rect[:, 1], rect[:, 2], color=GATE_COLOR, lw=2.0)
        tip = g.center + 0.5 * n
        ax.plot([g.center[0], tip[0]], [g.center[1], tip[1]], [g.center[2], tip[2]], color=GATE_COLOR, lw=1.0)
        ax.text(*(g.center + hh * eh * 1.15), str(idx + 1), color=GATE_COLOR, fontsize=8)
    ax.set_xlim3d(lo[0], hi[0])
    ax.set_ylim3d(lo[1], hi[1])
    ax.set_zlim3d(lo[2], hi[2])
    try:
        # metres look like metres, except that no axis is drawn shorter than a third of the
        # longest (a 10 m slalom 2 m high would be a flat strip whose tick labels overlap)
        spans = np.maximum(hi - lo, 1e-3)
        ax.set_box_aspect(tuple(np.maximum(spans, spans.max() / 3.0)))
    except AttributeError:  # matplotlib < 3.3
        pass


def viewer_shapes(scene: Scene, points, pad: float = 3.0) -> list:
    """The scene as :class:`mavpin.viewer.Shape` s: obstacles grey and translucent (half-spaces
    and unbounded cylinders cut to the box of ``points`` (K, 3) [m] grown by ``pad``), each gate as
    four orange bars of its rectangle."""
    from mavpin import lie
    from mavpin.viewer import Shape

    P = np.atleast_2d(np.asarray(points, dtype=float))
    lo, hi = P.min(axis=0) - pad, P.max(axis=0) + pad
    out = []
    for o in scene.obstacles:
        if isinstance(o, Sphere):
            out.append(Shape("sphere", (o.radius,), lie.se3(np.eye(3), o.center)))
        elif isinstance(o, Cylinder):
            z0 = o.z_min if np.isfinite(o.z_min) else lo[2]
            z1 = o.z_max if np.isfinite(o.z_max) else hi[2]
            out.append(Shape("cylinder", (o.radius, z1 - z0), lie.se3(np.eye(3), [*o.center, 0.5 * (z0 + z1)])))
        elif isinstance(o, Box):
            out.append(Shape("box", tuple(o.size), lie.se3(o.rotation, o.center)))
        elif isinstance(o, HalfSpace):  # a thin plate of the plane over the box, its face on the plane
            n = o.normal
            a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
            a /= np.linalg.norm(a)
            R = np.stack([a, np.cross(n, a), n], axis=1)
            c = 0.5 * (lo + hi)
            c = c - ((c - o.point) @ n) * n - 0.005 * n
            span = float(np.linalg.norm(hi - lo))
            out.append(Shape("box", (span, span, 0.01), lie.se3(R, c), opacity=0.15))
    for g in scene.gates:
        n, ew, eh = g.axes
        R = np.stack([n, ew, eh], axis=1)
        w, h, t = g.width, g.height, 0.05
        for off, size in ((0.5 * h * eh, (t, w + t, t)), (-0.5 * h * eh, (t, w + t, t)),
                          (0.5 * w * ew, (t, t, h + t)), (-0.5 * w * ew, (t, t, h + t))):
            out.append(Shape("box", size, lie.se3(R, g.center + off), colour=0xff7f0e, opacity=1.0))
    return out
