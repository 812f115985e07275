"""Rigid-body 6-DOF equations and one fixed RK4 step, in plain Python floats.

Derived from first principles (not from the thesis equations, which carry sign typos):

World NED, body FRD, R = Rz(psi) Ry(theta) Rx(phi) maps body to world.

    d(pos)/dt = v                                                      (world)
    dv/dt     = g e_z - (T/m) R e_z + F_ext/m - (c/m) v                 (thrust along -z_body)
    phi'      = p + (q sin(phi) + r cos(phi)) tan(theta)
    theta'    = q cos(phi) - r sin(phi)
    psi'      = (q sin(phi) + r cos(phi)) / cos(theta)
    I w' = tau - w x (I w) - w x (h_z e_z)                            (Euler, body)

with R e_z = (c(psi)s(theta)c(phi) + s(psi)s(phi), s(psi)s(theta)c(phi) - c(psi)s(phi),
c(theta)c(phi)) and h_z = J_TP * Omega_r the rotors' angular momentum along +z_body
(Omega_r = sum of CW speeds - sum of CCW speeds, seen from above). The gyroscopic term
-w x (h_z e_z) = (-q h_z, p h_z, 0).

Inputs are held constant over the step (rotor speeds change much slower than 1 ms). Position
does not feed back into the derivatives, so its RK4 update reduces to the Nystrom form
x + h v + h^2/6 (a1 + a2 + a3), which is the same numbers with fewer operations.

Everything is written out inline (no helper calls, no numpy): this function is the plant's
hot path and could be replaced by a compiled one with the same signature.
"""

from __future__ import annotations

from math import cos, sin

State = tuple[float, float, float, float, float, float,
              float, float, float, float, float, float]
"""x, y, z, vx, vy, vz (world NED), phi, theta, psi (rad), p, q, r (body rad/s)."""

Inputs = tuple[float, float, float, float, float, float, float, float, float]
"""T/m, ext ax, ay, az (world, gravity included), tau_x/Ixx, tau_y/Iyy, tau_z/Izz,
-h_z/Ixx, h_z/Iyy."""

Consts = tuple[float, float, float, float]
"""(Iyy-Izz)/Ixx, (Izz-Ixx)/Iyy, (Ixx-Iyy)/Izz, linear drag / m."""


def rk4_step(s: State, u: Inputs, k: Consts, h: float) -> State:
    """Advance the 12 rigid-body states by one RK4 step of ``h`` seconds."""
    x, y, z, vx, vy, vz, ph, th, ps, p, q, r = s
    at, fx, fy, fz, tp, tq, tr, gp, gq = u
    cqr, crp, cpq, kd = k
    h2 = 0.5 * h

    # Stage 1 at s.
    sph, cph = sin(ph), cos(ph)
    sth, cth = sin(th), cos(th)
    sps, cps = sin(ps), cos(ps)
    stc = sth * cph
    a1x = fx - at * (cps * stc + sps * sph) - kd * vx
    a1y = fy - at * (sps * stc - cps * sph) - kd * vy
    a1z = fz - at * cth * cph - kd * vz
    t = q * sph + r * cph
    e1p = p + t * sth / cth
    e1t = q * cph - r * sph
    e1s = t / cth
    w1p = tp + cqr * q * r + gp * q
    w1q = tq + crp * r * p + gq * p
    w1r = tr + cpq * p * q

    # Stage 2 at s + h/2 * k1.
    vx2, vy2, vz2 = vx + h2 * a1x, vy + h2 * a1y, vz + h2 * a1z
    ph2, th2, ps2 = ph + h2 * e1p, th + h2 * e1t, ps + h2 * e1s
    p2, q2, r2 = p + h2 * w1p, q + h2 * w1q, r + h2 * w1r
    sph, cph = sin(ph2), cos(ph2)
    sth, cth = sin(th2), cos(th2)
    sps, cps = sin(ps2), cos(ps2)
    stc = sth * cph
    a2x = fx - at * (cps * stc + sps * sph) - kd * vx2
    a2y = fy - at * (sps * stc - cps * sph) - kd * vy2
    a2z = fz - at * cth * cph - kd * vz2
    t = q2 * sph + r2 * cph
    e2p = p2 + t * sth / cth
    e2t = q2 * cph - r2 * sph
    e2s = t / cth
    w2p = tp + cqr * q2 * r2 + gp * q2
    w2q = tq + crp * r2 * p2 + gq * p2
    w2r = tr + cpq * p2 * q2

    # Stage 3 at s + h/2 * k2.
    vx3, vy3, vz3 = vx + h2 * a2x, vy + h2 * a2y, vz + h2 * a2z
    ph3, th3, ps3 = ph + h2 * e2p, th + h2 * e2t, ps + h2 * e2s
    p3, q3, r3 = p + h2 * w2p, q + h2 * w2q, r + h2 * w2r
    sph, cph = sin(ph3), cos(ph3)
    sth, cth = sin(th3), cos(th3)
    sps, cps = sin(ps3), cos(ps3)
    stc = sth * cph
    a3x = fx - at * (cps * stc + sps * sph) - kd * vx3
    a3y = fy - at * (sps * stc - cps * sph) - kd * vy3
    a3z = fz - at * cth * cph - kd * vz3
    t = q3 * sph + r3 * cph
    e3p = p3 + t * sth / cth
    e3t = q3 * cph - r3 * sph
    e3s = t / cth
    w3p = tp + cqr * q3 * r3 + gp * q3
    w3q = tq + crp * r3 * p3 + gq * p3
    w3r = tr + cpq * p3 * q3

    # Stage 4 at s + h * k3.
    vx4, vy4, vz4 = vx + h * a3x, vy + h * a3y, vz + h * a3z
    ph4, th4, ps4 = ph + h * e3p, th + h * e3t, ps + h * e3s
    p4, q4, r4 = p + h * w3p, q + h * w3q, r + h * w3r
    sph, cph = sin(ph4), cos(ph4)
    sth, cth = sin(th4), cos(th4)
    sps, cps = sin(ps4), cos(ps4)
    stc = sth * cph
    a4x = fx - at * (cps * stc + sps * sph) - kd * vx4
    a4y = fy - at * (sps * stc - cps * sph) - kd * vy4
    a4z = fz - at * cth * cph - kd * vz4
    t = q4 * sph + r4 * cph
    e4p = p4 + t * sth / cth
    e4t = q4 * cph - r4 * sph
    e4s = t / cth
    w4p = tp + cqr * q4 * r4 + gp * q4
    w4q = tq + crp * r4 * p4 + gq * p4
    w4r = tr + cpq * p4 * q4

    h6 = h / 6.0
    hh6 = h * h6
    return (
        x + h * vx + hh6 * (a1x + a2x + a3x),
        y + h * vy + hh6 * (a1y + a2y + a3y),
        z + h * vz + hh6 * (a1z + a2z + a3z),
        vx + h6 * (a1x + 2.0 * (a2x + a3x) + a4x),
        vy + h6 * (a1y + 2.0 * (a2y + a3y) + a4y),
        vz + h6 * (a1z + 2.0 * (a2z + a3z) + a4z),
        ph + h6 * (e1p + 2.0 * (e2p + e3p) + e4p),
        th + h6 * (e1t + 2.0 * (e2t + e3t) + e4t),
        ps + h6 * (e1s + 2.0 * (e2s + e3s) + e4s),
        p + h6 * (w1p + 2.0 * (w2p + w3p) + w4p),
        q + h6 * (w1q + 2.0 * (w2q + w3q) + w4q),
        r + h6 * (w1r + 2.0 * (w2r + w3r) + w4r),
    )


Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]


def rotation_matrix(phi: float, theta: float, psi: float) -> Mat3:
    """R = Rz(psi) Ry(theta) Rx(phi), body -> world (rows of the matrix)."""
    sph, cph = sin(phi), cos(phi)
    sth, cth = sin(theta), cos(theta)
    sps, cps = sin(psi), cos(psi)
    return (
        (cps * cth, cps * sth * sph - sps * cph, cps * sth * cph + sps * sph),
        (sps * cth, sps * sth * sph + cps * cph, sps * sth * cph - cps * sph),
        (-sth, cth * sph, cth * cph),
    )


def world_to_body(phi: float, theta: float, psi: float, v: Vec3) -> Vec3:
    """R^T v: a world (NED) vector in body (FRD) axes."""
    rm = rotation_matrix(phi, theta, psi)
    return (rm[0][0] * v[0] + rm[1][0] * v[1] + rm[2][0] * v[2],
            rm[0][1] * v[0] + rm[1][1] * v[1] + rm[2][1] * v[2],
            rm[0][2] * v[0] + rm[1][2] * v[1] + rm[2][2] * v[2])
