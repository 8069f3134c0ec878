"""A compiled Lie-group RK4 step of the closed-form dynamics: one vehicle fast, many at once.

:func:`rk4_step_function` builds, in CasADi ``SX``, exactly the step of
:func:`mavpin.integrate.erk_step` with the classical RK4 tableau (RKMK on the configuration group,
exact ``dexp⁻¹`` of SE(3) for the free flyer, thesis §2.4), with the accelerations from the
recursive closed form (:class:`mavpin.dynamics.recursive.TreeDynamics.forward`: rotor bodies,
tilt/arm joints, rotor wrenches eq. 3.1.5, wing and body-drag wrenches through
:func:`mavpin.aero.hooks.aero_hooks`, in a wind that may depend on time and position when it is
written with CasADi-aware operations, e.g. :class:`mavpin.wind.OneMinusCosineGust`):

    ``(q_next, v_next) = step(q, v, tau, [omega_in,] t, h)``

in Pinocchio's ordering (``docs/conventions.md``): ``q`` (nq,), ``v`` (nv,), ``tau`` (nv − 6,) the
joint torques (rotor bodies: ``direction ·`` motor torque) and ``omega_in`` the speeds of the input
rotors [rad/s], both held over the step; ``t`` [s] the time at the start of the step (for the
wind), ``h`` [s] the step. The stages are evaluated at ``t``, ``t + h/2`` and ``t + h`` (the
Pinocchio path evaluates its last stage one ulp below ``t + h``; for a held input this is the
same step).

:class:`CompiledStepper` generates C for that function (CasADi's code generator) plus a small
driver that loops over steps and over vehicles, compiles it once with the system C compiler
(``$CC``, ``gcc`` or ``cc``; ``-O2``) into ``$MAVPIN_CACHE/sim`` (default
``~/.cache/mavpin/sim``; a cache that cannot be written falls back to a temporary directory of
the process), named by the SHA-256 of the source and flags, and calls it through ``ctypes`` (the
GIL is released during a call, so :meth:`CompiledStepper.batch` runs its vehicles on several
threads). Without a compiler it falls back, with one note on stderr, to CasADi's interpreter (the
same numbers, slower): ``compiled`` tells which.

* :meth:`CompiledStepper.run`: ``K`` consecutive steps of one vehicle, the inputs held over each
  step (one row per step), in one call; the states after every step.
* :meth:`CompiledStepper.batch`: ``N`` vehicles (or disturbance draws) at once, each its own state
  and held inputs, ``steps`` steps each.

A non-finite state stops :meth:`run` at that step (returned count) and marks the vehicle in
:meth:`batch` (``ok`` False); nothing is checked inside a step (the caller passes unit
quaternions; the step keeps them unit to rounding).
"""
from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from . import lie
from .aero.hooks import aero_hooks
from .dynamics.casadi_functions import quaternion_to_rotation
from .dynamics.recursive import TreeDynamics
from .spatial import motion_from_pin, motion_to_pin
from .wind import as_wind

__all__ = ["rk4_step_function", "CompiledStepper", "SpeedLoop", "lanes_source", "simd_isa", "cache_dir", "DEFAULT_CFLAGS"]

DEFAULT_CFLAGS = ("-O2",)
"""Compiler flags of the step library (``$MAVPIN_SIM_CFLAGS`` overrides, split on spaces)."""

_FUNCTION = "mavpin_rk4_step"


def _quaternion_product(a, b):
    """``a ⊗ b`` of quaternions ``(x, y, z, w)``."""
    av, aw, bv, bw = a[0:3], a[3], b[0:3], b[3]
    return ca.vertcat(aw * bv + bw * av + ca.cross(av, bv), aw * bw - ca.dot(av, bv))


def _quaternion_exp(r):
    """Unit quaternion ``(x, y, z, w)`` of the rotation ``exp([r])`` (series below ‖r‖² = 1e−4)."""
    th2 = ca.sumsqr(r)
    small = th2 < 1e-4
    th = ca.sqrt(ca.if_else(small, 1.0, th2))
    k = ca.if_else(small, 0.5 - th2 / 48 + th2 ** 2 / 3840, ca.sin(th / 2) / th)
    c = ca.if_else(small, 1 - th2 / 8 + th2 ** 2 / 384, ca.cos(th / 2))
    return ca.vertcat(k * r, c)


@dataclass(frozen=True)
class SpeedLoop:
    """Rotor-body motors as speed loops inside the step (closed-loop runs,
    :mod:`mavpin.control.closed_loop`): motor torque ``τ_i = k_d,i ω_c,i² + gain_i (ω_c,i − θ̇_i)``
    clipped to ``[lower_i, upper_i]`` with ``lower/upper = (k/R)(∓u_max − k θ̇_i)`` for motors with
    a voltage limit (``k``, ``R``, ``u_max`` per rotor body, ``u_max = inf`` without), and at or
    above ``speed_max_i`` to at most the drag torque ``k_d,i θ̇_i²`` (a governor); the joint
    torque is ``direction_i τ_i``. All tuples in ``vehicle.body_rotors`` order."""

    k_drag: tuple
    gain: tuple
    torque_constant: tuple
    resistance: tuple
    voltage_max: tuple
    speed_max: tuple = ()


def rk4_step_function(vehicle, wind=None, name: str = _FUNCTION, speed_loop: SpeedLoop | None = None,
                      angle_input: bool = False) -> ca.Function:
    """The RKMK RK4 step of ``vehicle`` as a ``casadi.Function`` (module docstring): inputs
    ``q, v, tau[, omega_in][, omega_cmd], t, h``, outputs ``q_next, v_next``. ``wind``: ``None``, a
    constant (3,) [m/s] in ``{s}``, or a wind field ``f(p_s, t)`` built with CasADi-aware
    operations. With ``speed_loop`` the rotor bodies take speed commands ``omega_cmd`` [rad/s]
    (``vehicle.body_rotors`` order) through :class:`SpeedLoop` motors, added to ``tau``."""
    tree = TreeDynamics.from_vehicle(vehicle)
    m = vehicle.model
    nq, nv = m.nq, m.nv
    n_in = len(vehicle.input_rotors)
    q, v = ca.SX.sym("q", nq), ca.SX.sym("v", nv)
    tau = ca.SX.sym("tau", nv - 6)
    om = ca.SX.sym("omega_in", n_in)
    t, h = ca.SX.sym("t"), ca.SX.sym("h")
    w = as_wind(wind)
    p0 = q[0:3]
    quat0 = q[3:7]
    R0 = quaternion_to_rotation(quat0)
    layout = [j.nq for j in vehicle.joints]
    theta_in = ca.SX.sym("theta", len(layout))
    if angle_input:  # the joint angles given (the (cos, sin) of continuous joints' atan2 done outside)
        th0 = theta_in
    else:
        th0, i = [], 7
        for n in layout:
            th0.append(q[i] if n == 1 else ca.atan2(q[i + 1], q[i]))
            i += n
        th0 = ca.vertcat(*th0) if th0 else ca.SX(0, 1)

    body = vehicle.body_rotors
    oc = ca.SX.sym("omega_cmd", len(body) if speed_loop is not None else 0)

    def joint_torques(vv):
        if speed_loop is None or not body:
            return tau
        out = [tau[k] for k in range(nv - 6)]
        for i, r in enumerate(body):
            k = m.joints[r.joint_id].idx_v - 6
            wr = r.direction * vv[6 + k]
            tm = speed_loop.k_drag[i] * oc[i] ** 2 + speed_loop.gain[i] * (oc[i] - wr)
            if np.isfinite(speed_loop.voltage_max[i]):
                kk, RR, um = speed_loop.torque_constant[i], speed_loop.resistance[i], speed_loop.voltage_max[i]
                tm = ca.fmin(ca.fmax(tm, (kk / RR) * (-um - kk * wr)), (kk / RR) * (um - kk * wr))
            if speed_loop.speed_max and np.isfinite(speed_loop.speed_max[i]):
                tm = ca.if_else(wr >= speed_loop.speed_max[i], ca.fmin(tm, speed_loop.k_drag[i] * wr ** 2), tm)
            out[k] = out[k] + r.direction * tm
        return ca.vertcat(*out)

    def accel(ts, u, vv):
        """``a`` (nv,) at ``integrate(q, u)``, velocity ``vv``, time ``ts``."""
        S = motion_from_pin(u[0:6])  # tangent coordinates of the free flyer, thesis order (r, s)
        r, s = S[0:3], S[3:6]
        R = R0 @ lie.exp3(r)
        p = p0 + R0 @ (lie.P_matrix(r) @ s)
        V_b = motion_from_pin(vv[0:6])
        Vd, qdd = tree.forward(R, V_b, th0 + u[6:], vv[6:], joint_torques(vv), om if n_in else None,
                               aero_hooks(vehicle, w, ts), None, p)
        return ca.vertcat(motion_to_pin(Vd), qdd)

    def dexp_inv(u, vv):
        """``J(u)⁻¹ vv``: the SE(3) ``dexp⁻¹`` on the free flyer, identity on the joints."""
        x = lie.dexp_inv(motion_from_pin(u[0:6])) @ motion_from_pin(vv[0:6])
        return ca.vertcat(motion_to_pin(x), vv[6:])

    k1u, k1w = v, accel(t, ca.SX.zeros(nv), v)
    u2, v2 = h / 2 * k1u, v + h / 2 * k1w
    k2u, k2w = dexp_inv(u2, v2), accel(t + h / 2, u2, v2)
    u3, v3 = h / 2 * k2u, v + h / 2 * k2w
    k3u, k3w = dexp_inv(u3, v3), accel(t + h / 2, u3, v3)
    u4, v4 = h * k3u, v + h * k3w
    k4u, k4w = dexp_inv(u4, v4), accel(t + h, u4, v4)
    U = h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u)
    v_next = v + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
    S = motion_from_pin(U[0:6])
    r, s = S[0:3], S[3:6]
    parts, i, k = [p0 + R0 @ (lie.P_matrix(r) @ s), _quaternion_product(quat0, _quaternion_exp(r))], 7, 6
    for n in layout:
        if n == 1:
            parts.append(q[i] + U[k])
        else:  # (cos, sin) rotated by the joint's increment
            c, sn, cu, su = q[i], q[i + 1], ca.cos(U[k]), ca.sin(U[k])
            parts += [c * cu - sn * su, sn * cu + c * su]
        i += n
        k += 1
    ins = [q, v, tau] + ([om] if n_in else []) + ([oc] if speed_loop is not None else []) + [t, h] \
        + ([theta_in] if angle_input else [])
    names = ["q", "v", "tau"] + (["omega_in"] if n_in else []) + (["omega_cmd"] if speed_loop is not None else []) \
        + ["t", "h"] + (["theta"] if angle_input else [])
    return ca.Function(name, ins, [ca.vertcat(*parts), v_next], names, ["q_next", "v_next"])


_DRIVER = r"""
#include <math.h>
#include <stdlib.h>

#define NQ {nq}
#define NV {nv}
#define NJ {nj}
#define NI {ni}
#define NC {nc}
#define HAS_OC {has_oc}

static int finite_state(const casadi_real* q, const casadi_real* v) {{
  int k;
  for (k = 0; k < NQ; ++k) if (!isfinite(q[k])) return 0;
  for (k = 0; k < NV; ++k) if (!isfinite(v[k])) return 0;
  return 1;
}}

typedef struct {{ const casadi_real** arg; casadi_real** res; casadi_int* iw; casadi_real* w; }} work_t;

static int work_alloc(work_t* wk) {{
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  {fn}_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  wk->arg = (const casadi_real**) malloc(sizeof(casadi_real*) * (sz_arg > 8 ? sz_arg : 8));
  wk->res = (casadi_real**) malloc(sizeof(casadi_real*) * (sz_res > 2 ? sz_res : 2));
  wk->iw = (casadi_int*) malloc(sizeof(casadi_int) * (sz_iw > 1 ? sz_iw : 1));
  wk->w = (casadi_real*) malloc(sizeof(casadi_real) * (sz_w > 1 ? sz_w : 1));
  return wk->arg && wk->res && wk->iw && wk->w;
}}

static void work_free(work_t* wk) {{ free(wk->arg); free(wk->res); free(wk->iw); free(wk->w); }}

/* one step from (q, v) into (qn, vn) */
static int one_step(work_t* wk, const casadi_real* q, const casadi_real* v, const casadi_real* tau,
                    const casadi_real* om, const casadi_real* oc, casadi_real t, casadi_real h,
                    casadi_real* qn, casadi_real* vn) {{
  int a = 0;
  wk->arg[a++] = q; wk->arg[a++] = v; wk->arg[a++] = tau;
  if (NI) wk->arg[a++] = om;
  if (HAS_OC) wk->arg[a++] = oc;
  wk->arg[a++] = &t; wk->arg[a++] = &h;
  wk->res[0] = qn; wk->res[1] = vn;
  return {fn}(wk->arg, wk->res, wk->iw, wk->w, 0);
}}

/* K steps of one vehicle: qs (K+1, NQ), vs (K+1, NV) with row 0 the start; tau (K, NJ), om (K, NI)
   held over each step; times t0 + k h. Returns the number of steps taken (< K: non-finite). */
int mavpin_run(int K, double t0, double h, double* qs, double* vs, const double* tau, const double* om,
               const double* oc) {{
  work_t wk; int k;
  if (!work_alloc(&wk)) {{ work_free(&wk); return -1; }}
  for (k = 0; k < K; ++k) {{
    one_step(&wk, qs + (long) k * NQ, vs + (long) k * NV, tau + (long) k * NJ, om + (long) k * NI,
             oc + (long) k * NC, t0 + k * h, h, qs + (long) (k + 1) * NQ, vs + (long) (k + 1) * NV);
    if (!finite_state(qs + (long) (k + 1) * NQ, vs + (long) (k + 1) * NV)) {{ work_free(&wk); return k + 1; }}
  }}
  work_free(&wk);
  return K;
}}

/* N vehicles, `steps` steps each, in place: q (N, NQ), v (N, NV), tau (N, NJ), om (N, NI) held;
   ok[n] = 0 once vehicle n became non-finite (it is not stepped further). */
int mavpin_batch(int N, int steps, double t0, double h, double* q, double* v, const double* tau,
                 const double* om, const double* oc, int* ok) {{
  work_t wk; int n, k, j;
  casadi_real qn[NQ > 0 ? NQ : 1], vn[NV > 0 ? NV : 1];
  if (!work_alloc(&wk)) {{ work_free(&wk); return -1; }}
  for (n = 0; n < N; ++n) {{
    casadi_real* qq = q + (long) n * NQ; casadi_real* vv = v + (long) n * NV;
    if (!ok[n]) continue;
    for (k = 0; k < steps; ++k) {{
      one_step(&wk, qq, vv, tau + (long) n * NJ, om + (long) n * NI, oc + (long) n * NC, t0 + k * h, h, qn, vn);
      for (j = 0; j < NQ; ++j) qq[j] = qn[j];
      for (j = 0; j < NV; ++j) vv[j] = vn[j];
      if (!finite_state(qq, vv)) {{ ok[n] = 0; break; }}
    }}
  }}
  work_free(&wk);
  return 0;
}}
"""


def cache_dir() -> Path:
    """Where compiled step libraries are kept: ``$MAVPIN_CACHE/sim`` or ``~/.cache/mavpin/sim``."""
    d = os.environ.get("MAVPIN_CACHE")
    return (Path(d) if d else Path.home() / ".cache" / "mavpin") / "sim"


@functools.cache
def _temporary_dir() -> Path:
    return Path(tempfile.mkdtemp(prefix="mavpin-sim-"))


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=path, prefix=".probe-")
    except OSError:
        return False
    os.close(fd)
    os.unlink(probe)
    return True


def _flags() -> tuple[str, ...]:
    env = os.environ.get("MAVPIN_SIM_CFLAGS", "").split()
    return tuple(env) if env else DEFAULT_CFLAGS


class CompilerMissing(RuntimeError):
    """No C compiler, or it failed; the interpreted step is used instead."""


def _compile(function: ca.Function, nq: int, nv: int, nj: int, ni: int, nc: int, has_oc: bool) -> Path:
    """The shared library of ``function`` and the driver (cached by source hash)."""
    with tempfile.TemporaryDirectory(prefix="mavpin-sim-gen-") as tmp:
        gen = ca.CodeGenerator("step.c", {"with_header": False, "casadi_real": "double",
                                          "casadi_int": "long long int"})
        gen.add(function)
        gen.generate(tmp + os.sep)
        source = (Path(tmp) / "step.c").read_text()
    source += _DRIVER.format(nq=nq, nv=nv, nj=nj, ni=ni, nc=nc, has_oc=int(has_oc), fn=function.name())
    return _build(source, _flags(), ("-lm",), "step")


def _build(source: str, flags, libs, prefix: str) -> Path:
    """Compile ``source`` into a shared library in the cache (named by the hash of the source,
    flags and compiler), unless it is there already; returns its path."""
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise CompilerMissing("no C compiler found ($CC, gcc, cc)")
    key = hashlib.sha256((source + "\0" + " ".join(flags) + "\0" + cc).encode()).hexdigest()[:24]
    name = f"{prefix}-{key}.so"
    cached = cache_dir() / name
    if cached.exists():
        return cached
    out_dir = cache_dir() if _writable(cache_dir()) else _temporary_dir()
    if out_dir != cache_dir():
        print(f"mavpin: note: the cache {cache_dir()} cannot be written; the compiled simulation step goes "
              f"to {out_dir} for this process only (set MAVPIN_CACHE to a writable directory)", file=sys.stderr)
    target = out_dir / name
    with tempfile.TemporaryDirectory(prefix="mavpin-sim-cc-") as tmp:
        src = Path(tmp) / f"{prefix}.c"
        src.write_text(source)
        lib = Path(tmp) / name
        try:
            proc = subprocess.run([cc, *flags, "-fPIC", "-shared", str(src), "-o", str(lib), *libs],
                                  capture_output=True, text=True, timeout=600)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise CompilerMissing(f"{cc} could not be run ({exc})") from None
        if proc.returncode != 0:
            raise CompilerMissing(f"{cc} failed: {proc.stderr.strip().splitlines()[-1:] or proc.returncode}")
        staged = out_dir / f".{name}.{os.getpid()}.tmp"
        shutil.copyfile(lib, staged)
        os.replace(staged, target)  # atomic: a concurrent process sees the old or the new file
    return target


# -- many vehicles per instruction (SIMD lanes) ---------------------------------------------------
_ISA = {"e": (8, ("-mavx512f", "-mavx512dq", "-mfma"), "_mm512"),   # AVX-512: 8 doubles
        "d": (4, ("-mavx2", "-mfma"), "_mm256")}                     # AVX2: 4 doubles


def simd_isa() -> str | None:
    """``"e"`` (AVX-512), ``"d"`` (AVX2) or ``None``: the vector extension the lanes code uses
    (``$MAVPIN_SIM_LANES=off`` switches it off), from ``/proc/cpuinfo``."""
    if os.environ.get("MAVPIN_SIM_LANES", "").lower() in ("off", "0", "no"):
        return None
    try:
        flags = next((line.split(":", 1)[1].split() for line in Path("/proc/cpuinfo").read_text().splitlines()
                      if line.startswith("flags")), [])
    except OSError:
        return None
    if {"avx512f", "avx512dq", "fma"} <= set(flags):
        return "e"
    if {"avx2", "fma"} <= set(flags):
        return "d"
    return None


_UNARY = {ca.OP_SIN: "sin", ca.OP_COS: "cos", ca.OP_TAN: "tan", ca.OP_EXP: "exp", ca.OP_LOG: "log",
          ca.OP_TANH: "tanh", ca.OP_ASIN: "asin", ca.OP_ACOS: "acos", ca.OP_ATAN: "atan", ca.OP_SINH: "sinh",
          ca.OP_COSH: "cosh", ca.OP_ERF: "erf"}
_BINARY = {ca.OP_ATAN2: "atan2", ca.OP_POW: "pow", ca.OP_CONSTPOW: "pow"}


def lanes_source(function: ca.Function, isa: str, name: str = "mavpin_lanes") -> str:
    """C of ``function`` evaluated for ``L`` independent inputs at once (``L`` = 8 for AVX-512, 4
    for AVX2): CasADi's instruction list written with GCC vector types, one vector operation per
    instruction, the elementary functions from glibc's vector math library (libmvec). Inputs and
    outputs are blocks ``[nonzero][lane]``."""
    L, _, mm = _ISA[isa]

    def vname(fn, n):
        return f"_ZGV{isa}N{L}{'v' * n}_{fn}"

    def one(m):  # a lane mask (−1 / 0) as 1.0 / 0.0
        return f"__builtin_convertvector(-({m}), vd)"

    expr = {ca.OP_ASSIGN: "{0}", ca.OP_ADD: "{0}+{1}", ca.OP_SUB: "{0}-{1}", ca.OP_MUL: "{0}*{1}",
            ca.OP_DIV: "{0}/{1}", ca.OP_NEG: "-{0}", ca.OP_SQRT: mm + "_sqrt_pd({0})", ca.OP_SQ: "{0}*{0}",
            ca.OP_TWICE: "{0}+{0}", ca.OP_LT: one("{0}<{1}"), ca.OP_LE: one("{0}<={1}"),
            ca.OP_EQ: one("{0}=={1}"), ca.OP_NE: one("{0}!={1}"), ca.OP_NOT: one("{0}==Z"),
            ca.OP_AND: one("({0}!=Z)&({1}!=Z)"), ca.OP_OR: one("({0}!=Z)|({1}!=Z)"),
            ca.OP_FABS: "(vd)((vl){0}&ABS)", ca.OP_IF_ELSE_ZERO: "(vd)((vl){1}&({0}!=Z))",
            ca.OP_FMIN: mm + "_min_pd({0},{1})", ca.OP_FMAX: mm + "_max_pd({0},{1})", ca.OP_INV: "ONE/{0}",
            ca.OP_SIGN: "(" + one("{0}>Z") + "-" + one("{0}<Z") + ")"}
    used = {function.instruction_id(k) for k in range(function.n_instructions())}
    unknown = used - set(expr) - set(_UNARY) - set(_BINARY) - {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}
    if unknown:
        raise CompilerMissing(f"the lanes code has no vector form of CasADi operations {sorted(unknown)}")
    out = ["#include <immintrin.h>", "#include <string.h>",
           f"typedef double vd __attribute__((vector_size({8 * L})));",
           f"typedef long long vl __attribute__((vector_size({8 * L})));"]
    out += [f"extern vd {vname(_UNARY[op], 1)}(vd);" for op in sorted(used & set(_UNARY))]
    out += sorted({f"extern vd {vname(_BINARY[op], 2)}(vd, vd);" for op in used & set(_BINARY)})
    params = [f"const double* restrict in{i}" for i in range(function.n_in())] + \
             [f"double* restrict out{i}" for i in range(function.n_out())]
    out += [f"static void {name}({', '.join(params)}) {{",
            f"  const vd Z = {{{', '.join(['0.0'] * L)}}};", f"  const vd ONE = {{{', '.join(['1.0'] * L)}}};",
            f"  const vl ABS = {{{', '.join(['0x7fffffffffffffffLL'] * L)}}};",
            "  vd " + ", ".join(f"w{i}" for i in range(max(function.sz_w(), 1))) + ";"]
    for k in range(function.n_instructions()):
        op, i, o = function.instruction_id(k), function.instruction_input(k), function.instruction_output(k)
        a = [f"w{j}" for j in i]
        if op == ca.OP_INPUT:
            out.append(f"  memcpy(&w{o[0]}, in{i[0]} + {i[1] * L}, sizeof(vd));")
        elif op == ca.OP_OUTPUT:
            out.append(f"  memcpy(out{o[0]} + {o[1] * L}, &w{i[0]}, sizeof(vd));")
        elif op == ca.OP_CONST:
            out.append(f"  w{o[0]} = Z + {float(function.instruction_constant(k))!r};")
        elif op in _UNARY:
            out.append(f"  w{o[0]} = {vname(_UNARY[op], 1)}({a[0]});")
        elif op in _BINARY:
            out.append(f"  w{o[0]} = {vname(_BINARY[op], 2)}({a[0]}, {a[1]});")
        else:
            out.append(f"  w{o[0]} = " + expr[op].format(*a) + ";")
    out.append("}")
    return "\n".join(out) + "\n"


_LANES_DRIVER = r"""
#include <math.h>
#define L {L}
#define NQ {nq}
#define NV {nv}
#define NJ {nj}
#define NI {ni}
#define NC {nc}
#define M1(x) ((x) > 0 ? (x) : 1)
static const int JQ[M1(NJ)] = {{{jq}}};
static const int JN[M1(NJ)] = {{{jn}}};

/* N vehicles, `steps` steps each, L at a time, in place (as mavpin_batch); lanes past N repeat the
   last vehicle. ok[n] = 0 for a vehicle whose state is not finite at the end. */
int mavpin_lanes_batch(int N, int steps, double t0, double h, double* q, double* v, const double* tau,
                       const double* om, const double* oc, int* ok) {{
  double bq[NQ * L], bv[NV * L], bqn[NQ * L], bvn[NV * L], bt[M1(NJ) * L], bo[M1(NI) * L], bc[M1(NC) * L];
  double bth[M1(NJ) * L], bT[L], bH[L];
  int n0, l, k, s;
  for (n0 = 0; n0 < N; n0 += L) {{
    for (l = 0; l < L; ++l) {{
      long src = n0 + l < N ? n0 + l : N - 1;
      for (k = 0; k < NQ; ++k) bq[k * L + l] = q[src * NQ + k];
      for (k = 0; k < NV; ++k) bv[k * L + l] = v[src * NV + k];
      for (k = 0; k < NJ; ++k) bt[k * L + l] = tau[src * NJ + k];
      for (k = 0; k < NI; ++k) bo[k * L + l] = om[src * NI + k];
      for (k = 0; k < NC; ++k) bc[k * L + l] = oc[src * NC + k];
      bH[l] = h;
    }}
    for (s = 0; s < steps; ++s) {{
      for (l = 0; l < L; ++l) {{
        bT[l] = t0 + s * h;
        for (k = 0; k < NJ; ++k)
          bth[k * L + l] = JN[k] == 1 ? bq[JQ[k] * L + l] : atan2(bq[(JQ[k] + 1) * L + l], bq[JQ[k] * L + l]);
      }}
      mavpin_lanes({args});
      for (k = 0; k < NQ * L; ++k) bq[k] = bqn[k];
      for (k = 0; k < NV * L; ++k) bv[k] = bvn[k];
    }}
    for (l = 0; l < L && n0 + l < N; ++l) {{
      long dst = n0 + l;
      int fin = ok[dst];
      for (k = 0; k < NQ; ++k) {{ q[dst * NQ + k] = bq[k * L + l]; fin = fin && isfinite(bq[k * L + l]); }}
      for (k = 0; k < NV; ++k) {{ v[dst * NV + k] = bv[k * L + l]; fin = fin && isfinite(bv[k * L + l]); }}
      ok[dst] = fin;
    }}
  }}
  return 0;
}}
"""


def _compile_lanes(vehicle, wind, speed_loop, isa: str) -> Path:
    """The lanes library of the step with the joint angles as an input (no ``atan2`` in the vector
    code: the driver computes the angles of continuous joints per vehicle)."""
    f = rk4_step_function(vehicle, wind, speed_loop=speed_loop, angle_input=True)
    m = vehicle.model
    args = ["bq", "bv", "bt"] + (["bo"] if vehicle.input_rotors else []) + (["bc"] if speed_loop is not None else []) \
        + ["bT", "bH", "bth", "bqn", "bvn"]
    jq = ", ".join(str(j.idx_q) for j in vehicle.joints) or "0"
    jn = ", ".join(str(j.nq) for j in vehicle.joints) or "0"
    nc = len(vehicle.body_rotors) if speed_loop is not None else 0
    source = lanes_source(f, isa) + _LANES_DRIVER.format(
        L=_ISA[isa][0], nq=m.nq, nv=m.nv, nj=m.nv - 6, ni=len(vehicle.input_rotors), nc=nc, jq=jq, jn=jn,
        args=", ".join(args))
    return _build(source, ("-O2", *_ISA[isa][1]), ("-lmvec", "-lm"), f"lanes{isa}")


_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_DOUBLE_P)


class CompiledStepper:
    """RK4 steps of ``vehicle`` from the compiled :func:`rk4_step_function` (module docstring).

    vehicle : a :class:`~mavpin.description.vehicle.Vehicle`; wind : as in
    :func:`rk4_step_function`; compile : ``False`` uses CasADi's interpreter (no compiler needed).
    Attributes: ``function`` (the ``casadi.Function``), ``compiled`` (True when the C library is
    used), ``library`` (its path, or ``None``), ``nq``, ``nv``, ``n_joints``, ``n_inputs``.
    """

    def __init__(self, vehicle, wind=None, compile: bool = True, speed_loop: SpeedLoop | None = None):
        m = vehicle.model
        self.vehicle = vehicle
        self.nq, self.nv, self.n_joints, self.n_inputs = m.nq, m.nv, m.nv - 6, len(vehicle.input_rotors)
        self.speed_loop = speed_loop
        self.n_commands = len(vehicle.body_rotors) if speed_loop is not None else 0
        self._wind = wind
        self._lanes, self._lanes_tried, self.lanes = None, False, 0
        try:
            self.function = rk4_step_function(vehicle, wind, speed_loop=speed_loop)
        except (TypeError, ValueError, NotImplementedError, RuntimeError) as exc:
            raise ValueError(f"the compiled step needs a constant wind or a wind field written with "
                             f"CasADi-aware operations (mavpin.backend.ops); building it failed: {exc}") from None
        self.library, self._lib = None, None
        if compile:
            try:
                self.library = _compile(self.function, self.nq, self.nv, self.n_joints, self.n_inputs,
                                        self.n_commands, speed_loop is not None)
                lib = ctypes.CDLL(str(self.library))
                lib.mavpin_run.restype = ctypes.c_int
                lib.mavpin_run.argtypes = [ctypes.c_int, ctypes.c_double, ctypes.c_double, _DOUBLE_P,
                                           _DOUBLE_P, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P]
                lib.mavpin_batch.restype = ctypes.c_int
                lib.mavpin_batch.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_double,
                                             _DOUBLE_P, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P,
                                             ctypes.POINTER(ctypes.c_int)]
                self._lib = lib
            except (CompilerMissing, OSError) as exc:
                print(f"mavpin: note: the simulation step is not compiled ({exc}); using CasADi's "
                      "interpreter (same results, slower)", file=sys.stderr)
                self.library = None

    @property
    def compiled(self) -> bool:
        return self._lib is not None

    # -- inputs ------------------------------------------------------------------------------
    def _rows(self, x, K: int, n: int, label: str) -> np.ndarray:
        """``x`` as a C-contiguous (K, n) array: ``None`` → zeros, one row → repeated."""
        if x is None:
            if n and label in ("omega_in", "omega_cmd"):
                raise ValueError(f"vehicle {self.vehicle.name!r} needs {label} ({n} rotor speeds [rad/s])")
            return np.zeros((K, max(n, 1)))
        a = np.asarray(x, dtype=float)
        if a.ndim == 1:
            a = np.broadcast_to(a, (K, a.size))
        if a.shape != (K, n):
            raise ValueError(f"{label} has shape {a.shape}; expected ({K}, {n}) or ({n},)")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{label} holds non-finite values")
        return np.ascontiguousarray(a) if n else np.zeros((K, 1))

    # -- one vehicle ---------------------------------------------------------------------------
    def step(self, q, v, tau=None, omega_in=None, t: float = 0.0, h: float = 1e-3, omega_cmd=None):
        """One step: ``(q_next, v_next)``."""
        qs, vs, _ = self.run(q, v, 1, tau, omega_in, t, h, omega_cmd)
        return qs[1], vs[1]

    def run(self, q0, v0, K: int, tau=None, omega_in=None, t0: float = 0.0, h: float = 1e-3, omega_cmd=None):
        """``K`` steps of size ``h`` [s] from ``(q0, v0)`` at ``t0`` [s]: ``(q (K+1, nq), v (K+1, nv),
        steps)`` with row 0 the start; ``tau`` (K, nv − 6) or (nv − 6,), ``omega_in`` (K, n_in) or
        (n_in,), ``omega_cmd`` (K, n_body_rotors) with a speed loop, held over each step. ``steps < K``
        when the state became non-finite (rows after it are undefined)."""
        K = int(K)
        tau = self._rows(tau, K, self.n_joints, "tau")
        om = self._rows(omega_in, K, self.n_inputs, "omega_in")
        oc = self._rows(omega_cmd, K, self.n_commands, "omega_cmd")
        qs = np.zeros((K + 1, self.nq))
        vs = np.zeros((K + 1, self.nv))
        qs[0], vs[0] = q0, v0
        if self._lib is not None:
            done = self._lib.mavpin_run(K, float(t0), float(h), _ptr(qs), _ptr(vs), _ptr(tau), _ptr(om), _ptr(oc))
            if done < 0:
                raise MemoryError("the compiled step could not allocate its workspace")
            return qs, vs, int(done)
        for k in range(K):
            args = [qs[k], vs[k], tau[k][:self.n_joints]] + ([om[k]] if self.n_inputs else []) \
                + ([oc[k]] if self.speed_loop is not None else []) + [t0 + k * h, h]
            qn, vn = self.function(*args)
            qs[k + 1], vs[k + 1] = np.asarray(qn).ravel(), np.asarray(vn).ravel()
            if not (np.all(np.isfinite(qs[k + 1])) and np.all(np.isfinite(vs[k + 1]))):
                return qs, vs, k + 1
        return qs, vs, K

    # -- many vehicles -------------------------------------------------------------------------
    def _lanes_library(self):
        """The SIMD lanes library (:func:`lanes_source`), built at the first batch; ``None`` when the
        CPU has neither AVX-512 nor AVX2, or it cannot be built (then one note on stderr)."""
        if not self._lanes_tried:
            self._lanes_tried = True
            isa = simd_isa()
            if isa is not None and self._lib is not None:
                try:
                    lib = ctypes.CDLL(str(_compile_lanes(self.vehicle, self._wind, self.speed_loop, isa)))
                    lib.mavpin_lanes_batch.restype = ctypes.c_int
                    lib.mavpin_lanes_batch.argtypes = self._lib.mavpin_batch.argtypes
                    self._lanes, self.lanes = lib, _ISA[isa][0]
                except (CompilerMissing, OSError) as exc:
                    print(f"mavpin: note: the batched step runs one vehicle at a time ({exc})", file=sys.stderr)
        return self._lanes

    def batch(self, q, v, tau=None, omega_in=None, t0: float = 0.0, h: float = 1e-3, steps: int = 1,
              threads: int | None = None, omega_cmd=None, simd: bool = True):
        """``N`` vehicles at once, ``steps`` steps of ``h`` [s] each from ``t0``: ``q`` (N, nq),
        ``v`` (N, nv), ``tau`` (N, nv − 6) or (nv − 6,), ``omega_in`` (N, n_in) or (n_in,) held.
        Returns ``(q, v, ok)`` (new arrays; ``ok`` (N,) False for a vehicle that became
        non-finite). ``threads`` (default: the CPUs this process may use) split the vehicles.
        ``simd``: step 8 (AVX-512) or 4 (AVX2) vehicles per vector instruction (:func:`lanes_source`,
        built at the first call; ``lanes`` tells how many, 0 for one at a time); a vehicle then
        stops being finite only at the end of the call (it is stepped on with its neighbours)."""
        q = np.array(q, dtype=float, order="C", ndmin=2)
        v = np.array(v, dtype=float, order="C", ndmin=2)
        N = q.shape[0]
        if q.shape != (N, self.nq) or v.shape != (N, self.nv):
            raise ValueError(f"q has shape {q.shape} and v {v.shape}; expected ({N}, {self.nq}) and ({N}, {self.nv})")
        tau = self._rows(tau, N, self.n_joints, "tau")
        om = self._rows(omega_in, N, self.n_inputs, "omega_in")
        oc = self._rows(omega_cmd, N, self.n_commands, "omega_cmd")
        ok = np.ones(N, dtype=np.intc)
        if self._lib is None:
            fm = self.function.map(N)
            for k in range(int(steps)):
                args = [q.T, v.T, tau.T[:self.n_joints]] + ([om.T] if self.n_inputs else []) \
                    + ([oc.T] if self.speed_loop is not None else []) + [t0 + k * h, h]
                qn, vn = fm(*args)
                q, v = np.array(qn).T.copy(), np.array(vn).T.copy()
            ok[:] = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(v), axis=1)
            return q, v, ok.astype(bool)
        lanes = self._lanes_library() if simd else None
        run = self._lib.mavpin_batch if lanes is None else lanes.mavpin_lanes_batch
        block = self.lanes if lanes is not None else 1
        threads = max(1, min(threads or len(os.sched_getaffinity(0)), N))
        bounds = np.minimum(np.linspace(0, N, threads + 1) // block * block, N).astype(int)
        bounds[-1] = N

        def work(a, b):
            if b > a:
                run(b - a, int(steps), float(t0), float(h), _ptr(q[a:b]), _ptr(v[a:b]), _ptr(tau[a:b]),
                    _ptr(om[a:b]), _ptr(oc[a:b]), ok[a:b].ctypes.data_as(ctypes.POINTER(ctypes.c_int)))

        if threads == 1:
            work(0, N)
        else:
            pool = [threading.Thread(target=work, args=(bounds[i], bounds[i + 1])) for i in range(threads)]
            for th in pool:
                th.start()
            for th in pool:
                th.join()
        return q, v, ok.astype(bool)
