"""The Cosserat-rod model of a tendon-driven robot (``--model cosserat``, SPEC §11):
Rucker and Webster, "Statics and Dynamics of Continuum Robots With General Tendon
Routing and External Loading", IEEE T-RO 27(6) 2011, with straight routing.

The backbone's state along its arc length ``s`` is its position ``p``, orientation ``R``
(body to base frame), shear/extension strain ``v`` and curvature ``u`` (body frame); its
internal force and moment are ``n = R K_se (v - e3)`` and ``m = R K_bt u`` (``K_se =
diag(G A, G A, E A)``, ``K_bt = diag(E I, E I, G J)``). A tendon at ``r_i`` (disk frame)
with tension ``tau_i`` follows ``p + R r_i``; its body-frame tangent ``pb_i = u x r_i +
v`` makes it press on the backbone as a distributed load. Rucker and Webster's equations
(their (13)-(17), ``r_i' = 0``)::

    A_i = -tau_i / |pb_i|^3 hat(pb_i)^2,  B_i = hat(r_i) A_i,  G = -sum A_i hat(r_i),
    H = -sum B_i hat(r_i),  a_i = A_i (u x pb_i),  b_i = r_i x a_i
    [K_se + sum A_i, G; sum B_i, K_bt + H] [v'; u'] = [d; c]
    d = -u x K_se (v - e3) - R^T f - sum a_i,   c = -u x K_bt u - v x K_se (v - e3) - sum b_i
    p' = R v,  R' = R hat(u)

sum over the tendons present at ``s`` (a section's tendons run from the base up to its
last disk). Where tendons end, their pull ``F_i = -tau_i R pb_i / |pb_i|`` and its moment
``(R r_i) x F_i`` make ``n`` and ``m`` jump; a disk's weight makes ``n`` jump; the
backbone's weight is the distributed ``f``. At the tip ``n = F_ends + F_tip (+ the last
disk's weight and the payload)`` and ``m = L_ends + M_tip``. A jump also turns the
tangent of the tendons passing on, whose tension then pushes on the disk (``tau (t+ -
t-)``, and its moment): included here (fixed-point rounds), left out by
tdcr-modeling (``tendon_kinks=False`` does as it does); without it the whole robot's
equilibrium is off by about 1e-5 N on tdcr-modeling's example robot.

Shooting: the unknowns are ``v(0), u(0)`` (the base is clamped: ``p = 0``, ``R = I``);
the ODE is integrated with classical Runge-Kutta, gap by gap between disks, in steps of
at most ``max_step_mm``; Newton's method (finite-difference Jacobian, kept while a step
at least halves the residual; backtracking) drives the tip residual to zero. The
residual is dimensionless: the tip's force error times ``L^2 / (E I)`` and moment
error times ``L / (E I)`` (``L`` the robot's length; the tip's position error is about
``L`` times it), max-norm. A solve
starts from the last converged solution of the same model object (continuation); if that
fails it starts from the straight rod and steps the loads up in quarters.
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

import numpy as np
from numba import njit

from crplan.errors import ParameterError
from crplan.mechanics.model import Loads, MechanicsModel, Solution
from crplan.mechanics.robot import RobotDescription

#: The straight, unloaded rod's base state: no shear, unit stretch, no curvature.
STRAIGHT = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


@njit(cache=True)
def _solve_linear(a: np.ndarray, b: np.ndarray, x: np.ndarray) -> bool:
    """Solve ``a x = b`` (n x n) by Gaussian elimination with partial pivoting, in
    place (``a`` and ``b`` are overwritten); False if ``a`` is singular."""
    n = b.shape[0]
    for k in range(n):
        piv = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                piv = i
        if big == 0.0 or not math.isfinite(big):
            return False
        if piv != k:
            for j in range(n):
                a[k, j], a[piv, j] = a[piv, j], a[k, j]
            b[k], b[piv] = b[piv], b[k]
        for i in range(k + 1, n):
            f = a[i, k] / a[k, k]
            if f != 0.0:
                for j in range(k, n):
                    a[i, j] -= f * a[k, j]
                b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * x[j]
        x[i] = s / a[i, i]
    return True


@njit(cache=True)
def _tendon_terms(r: np.ndarray, tau: float, y: np.ndarray, m6: np.ndarray,
                  rhs: np.ndarray) -> float:
    """Add one tendon's ``A, G, B, H`` to the 6x6 system and ``a, b`` to its right side;
    return ``|pb|`` (the tendon's length per unit of backbone).

    Why this long: scalar code, one line per matrix entry, with no allocation and no
    BLAS call for 3x3 products (a third of the solve's time otherwise).
    """
    vx, vy, vz, ux, uy, uz = y[12], y[13], y[14], y[15], y[16], y[17]
    rx, ry, rz = r[0], r[1], r[2]
    px = uy * rz - uz * ry + vx
    py = uz * rx - ux * rz + vy
    pz = ux * ry - uy * rx + vz
    nrm = math.sqrt(px * px + py * py + pz * pz)
    if tau == 0.0:
        return nrm
    k = tau / nrm
    tx, ty, tz = px / nrm, py / nrm, pz / nrm
    # A = tau / |pb| (I - t t^T) = -tau / |pb|^3 hat(pb)^2 (symmetric)
    a00, a11, a22 = k * (1.0 - tx * tx), k * (1.0 - ty * ty), k * (1.0 - tz * tz)
    a01, a02, a12 = -k * tx * ty, -k * tx * tz, -k * ty * tz
    # B = hat(r) A, hat(r) = [[0, -rz, ry], [rz, 0, -rx], [-ry, rx, 0]]
    b00 = -rz * a01 + ry * a02
    b01 = -rz * a11 + ry * a12
    b02 = -rz * a12 + ry * a22
    b10 = rz * a00 - rx * a02
    b11 = rz * a01 - rx * a12
    b12 = rz * a02 - rx * a22
    b20 = -ry * a00 + rx * a01
    b21 = -ry * a01 + rx * a11
    b22 = -ry * a02 + rx * a12
    # G = -A hat(r) = B^T (A symmetric, hat(r) skew); H = -B hat(r)
    h00 = -(b01 * rz - b02 * ry)
    h01 = -(-b00 * rz + b02 * rx)
    h02 = -(b00 * ry - b01 * rx)
    h10 = -(b11 * rz - b12 * ry)
    h11 = -(-b10 * rz + b12 * rx)
    h12 = -(b10 * ry - b11 * rx)
    h20 = -(b21 * rz - b22 * ry)
    h21 = -(-b20 * rz + b22 * rx)
    h22 = -(b20 * ry - b21 * rx)
    m6[0, 0] += a00
    m6[0, 1] += a01
    m6[0, 2] += a02
    m6[1, 0] += a01
    m6[1, 1] += a11
    m6[1, 2] += a12
    m6[2, 0] += a02
    m6[2, 1] += a12
    m6[2, 2] += a22
    m6[0, 3] += b00
    m6[0, 4] += b10
    m6[0, 5] += b20
    m6[1, 3] += b01
    m6[1, 4] += b11
    m6[1, 5] += b21
    m6[2, 3] += b02
    m6[2, 4] += b12
    m6[2, 5] += b22
    m6[3, 0] += b00
    m6[3, 1] += b01
    m6[3, 2] += b02
    m6[4, 0] += b10
    m6[4, 1] += b11
    m6[4, 2] += b12
    m6[5, 0] += b20
    m6[5, 1] += b21
    m6[5, 2] += b22
    m6[3, 3] += h00
    m6[3, 4] += h01
    m6[3, 5] += h02
    m6[4, 3] += h10
    m6[4, 4] += h11
    m6[4, 5] += h12
    m6[5, 3] += h20
    m6[5, 4] += h21
    m6[5, 5] += h22
    wx = uy * pz - uz * py  # u x pb
    wy = uz * px - ux * pz
    wz = ux * py - uy * px
    ax = a00 * wx + a01 * wy + a02 * wz
    ay = a01 * wx + a11 * wy + a12 * wz
    az = a02 * wx + a12 * wy + a22 * wz
    rhs[0] -= ax
    rhs[1] -= ay
    rhs[2] -= az
    rhs[3] -= ry * az - rz * ay  # b = r x a
    rhs[4] -= rz * ax - rx * az
    rhs[5] -= rx * ay - ry * ax
    return nrm


@njit(cache=True)
def _derivatives(y: np.ndarray, gap: int, rod: Any, tau: np.ndarray, dy: np.ndarray,
                 speed: np.ndarray, work: Any) -> None:
    """``dy = y'`` at state ``y`` in gap ``gap``; ``speed[i] = |pb_i|`` for every tendon.
    ``rod`` is :func:`_rod`'s tuple, ``work`` ``(m6, rhs, x6)`` scratch arrays."""
    stiff, routing, last_gap, _gaps, f_line, _disk = rod
    m6, rhs, x6 = work
    vx, vy, vz, ux, uy, uz = y[12], y[13], y[14], y[15], y[16], y[17]
    nx, ny, nz = stiff[0] * vx, stiff[1] * vy, stiff[2] * (vz - 1.0)
    mx, my, mz = stiff[3] * ux, stiff[4] * uy, stiff[5] * uz
    m6[:, :] = 0.0
    for i in range(6):
        m6[i, i] = stiff[i]
    # R^T f: the distributed load in the body frame
    fb0 = y[3] * f_line[0] + y[6] * f_line[1] + y[9] * f_line[2]
    fb1 = y[4] * f_line[0] + y[7] * f_line[1] + y[10] * f_line[2]
    fb2 = y[5] * f_line[0] + y[8] * f_line[1] + y[11] * f_line[2]
    rhs[0] = -(uy * nz - uz * ny) - fb0
    rhs[1] = -(uz * nx - ux * nz) - fb1
    rhs[2] = -(ux * ny - uy * nx) - fb2
    rhs[3] = -(uy * mz - uz * my) - (vy * nz - vz * ny)
    rhs[4] = -(uz * mx - ux * mz) - (vz * nx - vx * nz)
    rhs[5] = -(ux * my - uy * mx) - (vx * ny - vy * nx)
    for i in range(routing.shape[0]):
        t = tau[i] if last_gap[i] >= gap else 0.0
        speed[i] = _tendon_terms(routing[i], t, y, m6, rhs)
    if not _solve_linear(m6, rhs, x6):
        x6[:] = np.nan
    for i in range(3):
        r0, r1, r2 = y[3 + 3 * i], y[4 + 3 * i], y[5 + 3 * i]
        dy[i] = r0 * vx + r1 * vy + r2 * vz  # p' = R v
        dy[3 + 3 * i] = r1 * uz - r2 * uy  # row i of R' = R hat(u): row_i x u
        dy[4 + 3 * i] = r2 * ux - r0 * uz
        dy[5 + 3 * i] = r0 * uy - r1 * ux
    for i in range(6):
        dy[12 + i] = x6[i]


@njit(cache=True)
def _jump(y: np.ndarray, gap: int, rod: Any, tau: np.ndarray, extra_force: np.ndarray,
          ends: np.ndarray) -> None:
    """The point loads at the disk ending gap ``gap``: the pull and moment of the tendons
    ending there and the disk's weight, plus ``extra_force``; ``ends`` (6,) receives
    their sum in the base frame (force, moment)."""
    stiff, routing, last_gap, _gaps, _f, disk = rod
    ends[:] = 0.0
    ends[0:3] = disk[gap] + extra_force
    for i in range(routing.shape[0]):
        if last_gap[i] != gap or tau[i] == 0.0:
            continue
        r = routing[i]
        pb = np.array([y[16] * r[2] - y[17] * r[1] + y[12], y[17] * r[0] - y[15] * r[2] + y[13],
                       y[15] * r[1] - y[16] * r[0] + y[14]])
        pb /= math.sqrt(pb[0] ** 2 + pb[1] ** 2 + pb[2] ** 2)
        f = np.zeros(3)
        rw = np.zeros(3)  # R r: the tendon's offset in the base frame
        for k in range(3):
            for j in range(3):
                f[k] -= tau[i] * y[3 + 3 * k + j] * pb[j]
                rw[k] += y[3 + 3 * k + j] * r[j]
        ends[0] += f[0]
        ends[1] += f[1]
        ends[2] += f[2]
        ends[3] += rw[1] * f[2] - rw[2] * f[1]
        ends[4] += rw[2] * f[0] - rw[0] * f[2]
        ends[5] += rw[0] * f[1] - rw[1] * f[0]


@njit(cache=True)
def _kink(before: np.ndarray, after: np.ndarray, gap: int, rod: Any, tau: np.ndarray,
          out: np.ndarray) -> None:
    """The point load (base frame, force and moment) that the tendons passing on put on
    the disk ending gap ``gap`` where the strains jump from ``before`` to ``after``: each
    one's tension times the change of its unit tangent, ``tau (t+ - t-)``, and its moment
    ``(R r) x`` that (``R`` does not jump)."""
    _stiff, routing, last_gap, _gaps, _f, _disk = rod
    out[:] = 0.0
    for i in range(routing.shape[0]):
        if last_gap[i] <= gap or tau[i] == 0.0:
            continue
        r = routing[i]
        d0, d1, d2 = 0.0, 0.0, 0.0  # t+ - t-, body frame
        for y, sign in ((after, 1.0), (before, -1.0)):
            px = y[16] * r[2] - y[17] * r[1] + y[12]
            py = y[17] * r[0] - y[15] * r[2] + y[13]
            pz = y[15] * r[1] - y[16] * r[0] + y[14]
            nrm = sign / math.sqrt(px * px + py * py + pz * pz)
            d0 += px * nrm
            d1 += py * nrm
            d2 += pz * nrm
        f0 = tau[i] * (after[3] * d0 + after[4] * d1 + after[5] * d2)
        f1 = tau[i] * (after[6] * d0 + after[7] * d1 + after[8] * d2)
        f2 = tau[i] * (after[9] * d0 + after[10] * d1 + after[11] * d2)
        w0 = after[3] * r[0] + after[4] * r[1] + after[5] * r[2]  # R r
        w1 = after[6] * r[0] + after[7] * r[1] + after[8] * r[2]
        w2 = after[9] * r[0] + after[10] * r[1] + after[11] * r[2]
        out[0] += f0
        out[1] += f1
        out[2] += f2
        out[3] += w1 * f2 - w2 * f1
        out[4] += w2 * f0 - w0 * f2
        out[5] += w0 * f1 - w1 * f0


@njit(cache=True)
def _apply_jump(y: np.ndarray, gap: int, rod: Any, tau: np.ndarray, ends: np.ndarray,
                kinks: bool, work: Any) -> None:
    """Make the strains ``y`` jump at the disk ending gap ``gap`` under the point load
    ``ends`` (base frame): ``n(s+) = n(s-) - F - kink``, ``m(s+) = m(s-) - L - kink
    moment``, as strains (``v -= K_se^-1 R^T F``, ...). The kink of the tendons passing
    on (:func:`_kink`) depends on the strains after the jump: fixed-point rounds (it is
    second order) unless ``kinks`` is False. ``work``: (kink, previous, before)."""
    stiff = rod[0]
    kink, previous, before = work
    if (ends[0] == 0.0 and ends[1] == 0.0 and ends[2] == 0.0 and ends[3] == 0.0
            and ends[4] == 0.0 and ends[5] == 0.0):
        return  # no point load here: no jump, no kink
    before[:] = y
    kink[:] = 0.0
    size = 1.0 + max(abs(ends[0]), abs(ends[1]), abs(ends[2]), abs(ends[3]),
                     abs(ends[4]), abs(ends[5]))
    for _ in range(50 if kinks else 1):  # a contraction: a few rounds
        for j in range(3):
            fb = (y[3 + j] * (ends[0] + kink[0]) + y[6 + j] * (ends[1] + kink[1])
                  + y[9 + j] * (ends[2] + kink[2]))
            lb = (y[3 + j] * (ends[3] + kink[3]) + y[6 + j] * (ends[4] + kink[4])
                  + y[9 + j] * (ends[5] + kink[5]))
            y[12 + j] = before[12 + j] - fb / stiff[j]
            y[15 + j] = before[15 + j] - lb / stiff[3 + j]
        if not kinks:
            break
        previous[:] = kink
        _kink(before, y, gap, rod, tau, kink)
        change = 0.0
        for j in range(6):
            change = max(change, abs(kink[j] - previous[j]))
        if change <= 1e-13 * size:
            break


@njit(cache=True)
def _integrate(x: np.ndarray, rod: Any, loads: Any, substeps: np.ndarray,
               states: np.ndarray, lengths: np.ndarray, residual: np.ndarray,
               kinks: bool = True) -> None:
    """Integrate from the base state ``x = (v(0), u(0))`` to the tip, gap by gap.

    ``states`` (gaps + 1, 18) receives the state at the base and after each disk's
    jump; ``lengths`` each tendon's path length over its own section's gaps;
    ``residual`` (6,) the tip's force and moment errors (N, N mm, base frame);
    ``kinks`` False leaves the passing tendons' kinks out (tdcr-modeling's jumps).
    """
    stiff, routing, last_gap, gaps, _f, _disk = rod
    tau, tip_force, tip_moment = loads
    n_t = routing.shape[0]
    y = np.zeros(18)
    y[3], y[7], y[11] = 1.0, 1.0, 1.0
    y[12:18] = x
    states[0] = y
    lengths[:] = 0.0
    first_gap = np.zeros(n_t, dtype=np.int64)  # a tendon's section starts after the
    for i in range(n_t):  # last gap of the section before it
        for j in range(n_t):
            if last_gap[j] < last_gap[i]:
                first_gap[i] = max(first_gap[i], last_gap[j] + 1)
    k1, k2, k3, k4, yt = (np.empty(18), np.empty(18), np.empty(18), np.empty(18),
                          np.empty(18))
    s1, s2, s3, s4 = np.empty(n_t), np.empty(n_t), np.empty(n_t), np.empty(n_t)
    work = (np.empty((6, 6)), np.empty(6), np.empty(6))
    ends = np.empty(6)
    work2 = (np.empty(6), np.empty(6), np.empty(18))  # kink, previous, before
    zero3 = np.zeros(3)
    n_gaps = gaps.shape[0]
    for g in range(n_gaps):
        h = gaps[g] / substeps[g]
        for _ in range(substeps[g]):
            _derivatives(y, g, rod, tau, k1, s1, work)
            for j in range(18):
                yt[j] = y[j] + 0.5 * h * k1[j]
            _derivatives(yt, g, rod, tau, k2, s2, work)
            for j in range(18):
                yt[j] = y[j] + 0.5 * h * k2[j]
            _derivatives(yt, g, rod, tau, k3, s3, work)
            for j in range(18):
                yt[j] = y[j] + h * k3[j]
            _derivatives(yt, g, rod, tau, k4, s4, work)
            for j in range(18):
                y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            for i in range(n_t):
                if first_gap[i] <= g <= last_gap[i]:
                    lengths[i] += h / 6.0 * (s1[i] + 2.0 * s2[i] + 2.0 * s3[i] + s4[i])
        last = g == n_gaps - 1
        _jump(y, g, rod, tau, tip_force if last else zero3, ends)
        if last:
            break
        _apply_jump(y, g, rod, tau, ends, kinks, work2)
        states[g + 1] = y
    states[n_gaps] = y
    for i in range(3):  # n = R K_se (v - e3), m = R K_bt u at the tip, less the loads
        n_i, m_i = 0.0, 0.0
        for j in range(3):
            strain = y[12 + j] - (1.0 if j == 2 else 0.0)
            n_i += y[3 + 3 * i + j] * stiff[j] * strain
            m_i += y[3 + 3 * i + j] * stiff[3 + j] * y[15 + j]
        residual[i] = n_i - ends[i]
        residual[3 + i] = m_i - ends[3 + i] - tip_moment[i]


@njit(cache=True)
def _scaled_norm(residual: np.ndarray, scale: np.ndarray) -> float:
    """``max |residual_i scale_i|``, infinite if any is not finite."""
    out = 0.0
    for i in range(6):
        v = abs(residual[i] * scale[i])
        if not math.isfinite(v):
            return math.inf
        out = max(out, v)
    return out


@njit(cache=True)
def _jacobian(x: np.ndarray, res: np.ndarray, rod: Any, loads: Any, substeps: np.ndarray,
              control: Any, work: Any, jac: np.ndarray) -> None:
    """The scaled residual's Jacobian at ``x`` by forward differences (6 shots)."""
    scale, _tol, _max, kinks = control
    states, lengths, trial, trial_res = work
    steps = (1e-7, 1e-7, 1e-7, 1e-8, 1e-8, 1e-8)  # strain; curvature per mm
    for j in range(6):
        trial[:] = x
        trial[j] += steps[j]
        _integrate(trial, rod, loads, substeps, states, lengths, trial_res, kinks)
        for i in range(6):
            jac[i, j] = (trial_res[i] - res[i]) * scale[i] / steps[j]


@njit(cache=True)
def _newton(x: np.ndarray, rod: Any, loads: Any, substeps: np.ndarray, control: Any,
            states: np.ndarray, lengths: np.ndarray) -> tuple[float, int]:
    """Shoot: Newton's method on ``x = (v(0), u(0))`` (in place) until the scaled tip
    residual is below ``control``'s tolerance; returns (residual, iterations). The last
    call of :func:`_integrate` is at the returned ``x`` (``states`` hold its shape).

    The Jacobian is kept while a step at least halves the residual (each fresh one costs
    six shots), made afresh when a step does less; a fresh one's step is backtracked.
    """
    scale, tolerance, max_iterations, kinks = control
    res = np.empty(6)
    trial_res = np.empty(6)
    trial = np.empty(6)
    _integrate(x, rod, loads, substeps, states, lengths, res, kinks)
    norm = _scaled_norm(res, scale)
    kept = np.empty((6, 6))
    jac = np.empty((6, 6))
    rhs = np.empty(6)
    dx = np.empty(6)
    work = (states, lengths, trial, trial_res)
    have = False  # a Jacobian is kept
    is_fresh = False  # ... and was made at the current x
    at_x = True  # the last shot was at x (states hold its shape)
    it = 0
    while norm > tolerance and it < max_iterations and math.isfinite(norm):
        if not have:
            _jacobian(x, res, rod, loads, substeps, control, work, kept)
            have, is_fresh, at_x = True, True, False
        jac[:, :] = kept
        for i in range(6):
            rhs[i] = -res[i] * scale[i]
        if not _solve_linear(jac, rhs, dx):
            break
        lam = 1.0
        accepted = False
        for _ in range(30 if is_fresh else 1):
            for i in range(6):
                trial[i] = x[i] + lam * dx[i]
            _integrate(trial, rod, loads, substeps, states, lengths, trial_res, kinks)
            at_x = False
            trial_norm = _scaled_norm(trial_res, scale)
            if trial_norm < norm:
                accepted = True
                break
            lam *= 0.5
        it += 1
        if not accepted:
            if is_fresh:
                break
            have = False  # a kept Jacobian's step failed: make it afresh
            continue
        have = trial_norm < 0.5 * norm  # keep it only while it works well
        is_fresh = False
        x[:] = trial
        res[:] = trial_res
        norm = trial_norm
        at_x = True
    if not at_x:
        _integrate(x, rod, loads, substeps, states, lengths, res, kinks)
    return norm, it


def _rod(robot: RobotDescription, gravity: bool) -> tuple[np.ndarray, ...]:
    """The robot as the kernels' tuple: (stiffness (6,), routing (n, 3), each tendon's
    last gap (n,), gap lengths (gaps,), backbone weight per mm (3,), each disk's weight
    (gaps, 3))."""
    gaps = robot.gap_lengths_mm()
    last_gap = robot.section_last_gap()[robot.tendon_section()].astype(np.int64)
    disk = np.tile(robot.disk_weight_n(gravity), (len(gaps), 1))
    return (robot.stiffness(), robot.tendon_positions_mm(), last_gap, gaps,
            robot.line_weight_n_per_mm(gravity), disk)


def _frames(states: np.ndarray) -> np.ndarray:
    """The 4x4 frames of the states ``(..., 18)``."""
    out = np.zeros((len(states), 4, 4))
    out[:, :3, :3] = states[:, 3:12].reshape(-1, 3, 3)
    out[:, :3, 3] = states[:, :3]
    out[:, 3, 3] = 1.0
    return out


class CosseratModel(MechanicsModel):
    """The Cosserat-rod model (module docstring), for one robot.

    Examples
    --------
    >>> from crplan.mechanics.robot import load_robot
    >>> robot = load_robot("tdcr-example")
    >>> s = CosseratModel(robot).solve(Loads.of(robot, [4, 0, 0, 0, 2, 0]))
    >>> s.converged, s.tip_mm.round(1).tolist()
    (True, [127.6, 143.5, 336.4])
    """

    name: ClassVar[str] = "cosserat"

    def __init__(self, robot: RobotDescription, *, max_step_mm: float = 10.0,
                 tolerance: float = 1e-8, max_iterations: int = 50,
                 tendon_kinks: bool = True) -> None:
        super().__init__(robot)
        if not (math.isfinite(max_step_mm) and max_step_mm > 0):
            raise ParameterError(f"max_step_mm = {max_step_mm!r}: expected a positive number")
        if not (math.isfinite(tolerance) and tolerance > 0) or max_iterations < 1:
            raise ParameterError(f"tolerance {tolerance!r}, max_iterations {max_iterations!r}:"
                                 f" expected a positive tolerance and at least 1 iteration")
        self.max_step_mm = float(max_step_mm)
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.tendon_kinks = bool(tendon_kinks)
        gaps = robot.gap_lengths_mm()
        self._substeps = np.maximum(1, np.ceil(gaps / self.max_step_mm - 1e-9)).astype(np.int64)
        length, ei = robot.total_length_mm, robot.bending_stiffness_nmm2
        self._control = (np.array([length ** 2 / ei] * 3 + [length / ei] * 3),
                         self.tolerance, self.max_iterations, self.tendon_kinks)
        self._rods = {False: _rod(robot, False), True: _rod(robot, True)}
        self._guess = STRAIGHT.copy()

    def get_params(self) -> dict[str, Any]:
        return {"model": self.name, "max_step_mm": self.max_step_mm,
                "tolerance": self.tolerance, "max_iterations": self.max_iterations,
                "tendon_kinks": self.tendon_kinks}

    def _shoot(self, x: np.ndarray, loads: Loads, fraction: float = 1.0
               ) -> tuple[float, int, np.ndarray, np.ndarray]:
        rod = self._rods[loads.gravity]
        if fraction != 1.0:
            rod = (*rod[:4], rod[4] * fraction, rod[5] * fraction)
        kernel_loads = (loads.tendon_forces_n * fraction, loads.tip_load_n(self.robot) * fraction,
                        loads.tip_moment_nmm * fraction)
        states = np.empty((len(rod[3]) + 1, 18))
        lengths = np.empty(self.robot.n_tendons)
        norm, it = _newton(x, rod, kernel_loads, self._substeps, self._control, states, lengths)
        return norm, it, states, lengths

    def reset(self) -> None:
        """Forget the last solution: the next solve starts from the straight rod."""
        self._guess = STRAIGHT.copy()

    def solve(self, loads: Loads) -> Solution:
        """The shape under ``loads``: shooting from the last solution, then (if that fails)
        from the straight rod with the loads stepped up in quarters."""
        start = time.perf_counter()
        x = self._guess.copy()
        norm, it, states, lengths = self._shoot(x, loads)
        total = it
        if not norm <= self.tolerance:
            x = STRAIGHT.copy()
            for fraction in (0.25, 0.5, 0.75, 1.0):
                norm, it, states, lengths = self._shoot(x, loads, fraction)
                total += it
        converged = bool(norm <= self.tolerance)
        if converged:
            self._guess = x.copy()
        frame = np.eye(4)
        frame[:3, :3] = states[-1, 3:12].reshape(3, 3)
        frame[:3, 3] = states[-1, :3]
        return Solution(self.name, states[-1, :3].copy(), frame, states[:, :3].copy(),
                        loads.tendon_forces_n.copy(), lengths, converged, float(norm), total,
                        time.perf_counter() - start, states[0, 12:18].copy(),
                        _frames(states))
