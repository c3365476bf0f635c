"""Kinematic model of the compatibility check: state equations, measurement models, Jacobians.

Flat earth, body axes, ground-relative body velocities (Klein & Morelli, *Aircraft System
Identification*, 2006, sec. 10.2, Eqs. 10.2-10.5; Jategaonkar 2015, sec. 10.2). The specific forces
measured by the accelerometers are inputs; the body rates are not recorded, so they are states
driven by angular-acceleration states that are random walks (a second-order model, notes option B).
The wind is a random walk in NED axes, the instrument biases are (nearly) constant.

The state equations carry no moment model: what the smoother knows of the angular accelerations
comes from the attitudes, the heading, the specific forces through the velocity equations and,
optionally, the moment relations (pseudo-measurements ``moment_l/m/n`` in the recorded controls,
:mod:`neurofuzzy.flight.compat`, "Moment relation"). That bounds the moment coefficients derived
from them; see :mod:`neurofuzzy.flight.coefficients` ("Accuracy and what limits it").

State vector (SI, radians), index constants below:
``u, v, w`` ground-relative body velocity [m/s]; ``phi, theta, psi`` Euler angles 3-2-1 (psi not
wrapped inside the filter); ``h`` height of the CG above the runway [m, up] (the radio height is
that of the main gear: :func:`radio_height`); ``x_N, y_E`` position [m]; ``p, q, r`` body rates
[rad/s]; ``p_dot, q_dot, r_dot`` [rad/s^2]; ``W_N, W_E, W_D`` velocity of the air [m/s, NED];
``b_ax, b_ay, b_aN`` accelerometer biases [m/s^2] (measured = true + bias); ``b_alpha`` vane
bias, ``b_psi`` heading bias [rad]; optionally ``CY0, CYb, CYdr`` of the side-force relation,
``CN0, CNa`` of the normal-force relation (aerodynamic measurement models of a_y and a_N) and
the 16 :data:`MOMENT_STATES` of the moment relations.

Every function takes one state vector ``x: (n,)`` and returns values with their analytical
Jacobians (tested against finite differences).
"""

from __future__ import annotations

import math

import numpy as np

from neurofuzzy.flight.atmosphere import G0

__all__ = [
    "BASE_STATES",
    "SIDE_FORCE_STATES",
    "NORMAL_FORCE_STATES",
    "MOMENT_STATES",
    "state_names",
    "dcm",
    "derivative",
    "transition",
    "normal_gravity",
    "air_velocity",
    "air_data",
    "measurement",
    "moment_model",
    "radio_height",
    "MOMENT_RATE",
    "MEASUREMENTS",
    "ANGLE_MEASUREMENTS",
]

BASE_STATES = (
    "u", "v", "w", "phi", "theta", "psi", "h", "x_N", "y_E", "p", "q", "r",
    "p_dot", "q_dot", "r_dot", "W_N", "W_E", "W_D", "b_ax", "b_ay", "b_aN", "b_alpha", "b_psi",
)
SIDE_FORCE_STATES = ("CY0", "CYb", "CYdr")
NORMAL_FORCE_STATES = ("CN0", "CNa")
# Moment-relation parameters: equivalent coefficients of p_dot, q_dot, r_dot (see measurement()).
MOMENT_STATES = (
    "l_0", "l_b", "l_p", "l_r", "l_da", "l_dr",
    "m_0", "m_N", "m_q", "m_de",
    "n_0", "n_b", "n_p", "n_r", "n_da", "n_dr",
)

U, V, W, PHI, THE, PSI, H, XN, YE, P, Q, R, PD, QD, RD = range(15)
WN, WE, WD, BAX, BAY, BAN, BAL, BPS = range(15, 23)
CY0, CYB, CYDR = range(23, 26)
CN0, CNA = range(26, 28)
L0, M0, N0 = 28, 34, 38  # first parameter of each axis' moment relation

# Moment-relation channel -> the angular-acceleration state it models.
MOMENT_RATE = {"moment_l": PD, "moment_m": QD, "moment_n": RD}

# Measurement models by channel name; the angle channels have wrapped innovations.
MEASUREMENTS = (
    "theta", "phi", "psi", "V_G", "drift", "hdot", "alpha", "V_a", "h_radio",
    "V_N", "V_E", "x_N", "y_E", "a_y", "a_N", "W_N", "W_E", "W_D", "moment_l", "moment_m", "moment_n",
)
ANGLE_MEASUREMENTS = frozenset({"psi", "drift"})


def state_names(side_force: bool, normal_force: bool = False, moment: bool = False) -> tuple[str, ...]:
    """Names of the state vector, in order: 23 states, + 3 side-force parameters, + 2
    normal-force parameters, + 16 moment-relation parameters; a group is also carried (held)
    when a later one is used, to keep the indices fixed."""
    aero = SIDE_FORCE_STATES if (side_force or normal_force or moment) else ()
    normal = NORMAL_FORCE_STATES if (normal_force or moment) else ()
    return BASE_STATES + aero + normal + (MOMENT_STATES if moment else ())


def dcm(phi: float, theta: float, psi: float) -> tuple[np.ndarray, np.ndarray]:
    """L_BE (NED -> body) and its partial derivatives.

    Returns: ``L (3, 3)`` and ``dL (3, 3, 3)`` with ``dL[i] = dL/d(phi, theta, psi)[i]``.
    """
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    # L_BE = R_x(phi) R_y(theta) R_z(psi)   (Etkin & Reid, Dynamics of Flight, eq. 4.4,4)
    row1 = [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct]
    row2 = [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct]
    L = np.array([[ct * cp, ct * sp, -st], row1, row2])
    dL = np.empty((3, 3, 3))
    # d/dphi: row0 = 0, row1 = row2, row2 = -row1
    dL[0, 0] = 0.0
    dL[0, 1] = L[2]
    dL[0, 2] = -L[1]
    # d/dtheta
    dL[1] = [[-st * cp, -st * sp, -ct],
             [sf * ct * cp, sf * ct * sp, -sf * st],
             [cf * ct * cp, cf * ct * sp, -cf * st]]
    # d/dpsi
    dL[2] = [[-ct * sp, ct * cp, 0.0],
             [-sf * st * sp - cf * cp, sf * st * cp - cf * sp, 0.0],
             [-cf * st * sp + sf * cp, cf * st * cp + sf * sp, 0.0]]
    return L, dL


def normal_gravity(latitude: float, height: float = 0.0) -> float:
    """WGS-84 normal gravity [m/s^2] at geodetic ``latitude`` [rad] and ``height`` [m].

    Somigliana's formula with the free-air gradient (NIMA TR8350.2, 2000, Eqs. 4-1 and 4-3);
    9.7803 m/s^2 at the equator, 9.8322 m/s^2 at the poles.
    """
    s2 = math.sin(latitude) ** 2
    # g = g_e (1 + k sin^2 lat) / sqrt(1 - e^2 sin^2 lat)
    g_surface = 9.7803253359 * (1.0 + 0.00193185265241 * s2) / math.sqrt(1.0 - 0.00669437999013 * s2)
    # free-air reduction, first order in h
    return g_surface - 3.086e-6 * height


def derivative(x: np.ndarray, accel: np.ndarray, g: float = G0) -> tuple[np.ndarray, np.ndarray]:
    """State derivative f(x, a) and its Jacobian A = df/dx.

    Args:
        x: state, shape ``(n,)``.
        accel: measured specific forces ``(a_x, a_y, a_N)`` [m/s^2], shape ``(3,)``
            (``a_N = -a_z``, +g in level flight).
        g: gravitational acceleration [m/s^2].

    Returns: ``f (n,)``, ``A (n, n)``.
    """
    n = x.shape[0]
    u, v, w = x[U], x[V], x[W]
    phi, theta = x[PHI], x[THE]
    p, q, r = x[P], x[Q], x[R]
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    tt = st / ct
    ax = accel[0] - x[BAX]
    ay = accel[1] - x[BAY]
    az = -(accel[2] - x[BAN])
    L, dL = dcm(phi, theta, x[PSI])
    uvw = x[U:W + 1]
    v_ned = L.T @ uvw  # (3,) ground velocity V_N, V_E, V_D
    dv_ned = (uvw @ dL).T  # (3 NED, 3 angles): d v_ned / d(phi, theta, psi)
    qs_rc = q * sf + r * cf
    qc_rs = q * cf - r * sf

    f = np.zeros(n)
    A = np.zeros((n, n))
    # Force equations, ground-relative body velocities (Klein & Morelli 2006, Eq. 10.2)
    # u' = r v - q w - g sin(theta) + a_x
    f[U] = r * v - q * w - g * st + ax
    A[U, V], A[U, W], A[U, R], A[U, Q], A[U, THE], A[U, BAX] = r, -q, v, -w, -g * ct, -1.0
    # v' = p w - r u + g cos(theta) sin(phi) + a_y
    f[V] = p * w - r * u + g * ct * sf + ay
    A[V, W], A[V, P], A[V, U], A[V, R] = p, w, -r, -u
    A[V, THE], A[V, PHI], A[V, BAY] = -g * st * sf, g * ct * cf, -1.0
    # w' = q u - p v + g cos(theta) cos(phi) + a_z,  a_z = -(a_N - b_aN)
    f[W] = q * u - p * v + g * ct * cf + az
    A[W, U], A[W, Q], A[W, V], A[W, P] = q, u, -p, -v
    A[W, THE], A[W, PHI], A[W, BAN] = -g * st * cf, -g * ct * sf, 1.0
    # Euler-angle kinematics (Klein & Morelli 2006, Eq. 10.3)
    # phi' = p + tan(theta) (q sin(phi) + r cos(phi))
    f[PHI] = p + tt * qs_rc
    A[PHI, P], A[PHI, Q], A[PHI, R] = 1.0, tt * sf, tt * cf
    A[PHI, PHI], A[PHI, THE] = tt * qc_rs, qs_rc / ct**2
    # theta' = q cos(phi) - r sin(phi)
    f[THE] = qc_rs
    A[THE, Q], A[THE, R], A[THE, PHI] = cf, -sf, -qs_rc
    # psi' = (q sin(phi) + r cos(phi)) / cos(theta)
    f[PSI] = qs_rc / ct
    A[PSI, Q], A[PSI, R], A[PSI, PHI], A[PSI, THE] = sf / ct, cf / ct, qc_rs / ct, qs_rc * st / ct**2
    # Navigation equations (Eq. 10.4): [x_N', y_E', -h'] = L_BE^T [u, v, w]
    f[XN], f[YE], f[H] = v_ned[0], v_ned[1], -v_ned[2]
    A[XN, U:W + 1], A[YE, U:W + 1], A[H, U:W + 1] = L[:, 0], L[:, 1], -L[:, 2]
    A[XN, PHI:PSI + 1], A[YE, PHI:PSI + 1], A[H, PHI:PSI + 1] = dv_ned[0], dv_ned[1], -dv_ned[2]
    # Second-order rate model: p' = p_dot, p_dot' = 0 + white noise (random walk)
    f[P:R + 1] = x[PD:RD + 1]
    A[P, PD], A[Q, QD], A[R, RD] = 1.0, 1.0, 1.0
    return f, A


def transition(x: np.ndarray, accel0: np.ndarray, accel1: np.ndarray, dt: float, g: float = G0):
    """One step of the state equations by a second-order Taylor expansion.

    Args:
        x: state at t_k, ``(n,)``; accel0, accel1: specific forces at t_k and t_k+1, ``(3,)``.
        dt: step [s]; g: gravitational acceleration [m/s^2].

    Returns: ``x_k+1 (n,)`` and the transition matrix ``Phi (n, n)``.
    """
    f, A = derivative(x, accel0, g)
    # d f/dt = A f + B a'  with B a' = (a_x', a_y', -a_N') entering u', v', w'
    a_dot = (accel1 - accel0) / dt
    fdot = A @ f
    fdot[U] += a_dot[0]
    fdot[V] += a_dot[1]
    fdot[W] -= a_dot[2]
    # x_k+1 = x_k + dt f + dt^2/2 (A f + B a')      (Taylor series, 2nd order)
    x_next = x + dt * f + 0.5 * dt * dt * fdot
    # Phi = I + dt A + dt^2/2 A^2
    Phi = dt * A + (0.5 * dt * dt) * (A @ A)
    Phi.flat[:: x.shape[0] + 1] += 1.0  # + I
    return x_next, Phi


def air_velocity(x: np.ndarray, L: np.ndarray, dL: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Air-relative body velocity [u_a, v_a, w_a] = [u, v, w] - L_BE [W_N, W_E, W_D].

    Returns: ``va (3,)`` [m/s] and ``J (3, n)`` = d va / dx.
    """
    wind = x[WN:WD + 1]
    va = x[U:W + 1] - L @ wind
    J = np.zeros((3, x.shape[0]))
    J[:, U:W + 1] = np.eye(3)
    J[:, PHI:PSI + 1] = -(dL @ wind).T  # (3 body, 3 angles)
    J[:, WN:WD + 1] = -L
    return va, J


def air_data(x: np.ndarray, L: np.ndarray | None = None, dL: np.ndarray | None = None):
    """True airspeed, angle of attack and sideslip with their gradients.

    ``V = |v_a|``, ``alpha = atan2(w_a, u_a)``, ``beta = asin(v_a / V)`` (Klein & Morelli 2006,
    Eq. 3.34). Returns ``(V, alpha, beta)`` and ``G (3, n)``, the gradients of the three.
    """
    if L is None:
        L, dL = dcm(x[PHI], x[THE], x[PSI])
    va, J = air_velocity(x, L, dL)
    ua, vb, wa = va
    V = math.sqrt(ua * ua + vb * vb + wa * wa)
    uw2 = ua * ua + wa * wa
    G = np.empty((3, x.shape[0]))
    G[0] = (va / V) @ J
    G[1] = (np.array([-wa, 0.0, ua]) / uw2) @ J
    # d beta / d va = (e_y V^2 - v_a va) / (V^2 sqrt(V^2 - v_a^2))
    G[2] = ((np.array([0.0, V * V, 0.0]) - vb * va) / (V * V * math.sqrt(uw2))) @ J
    return (V, math.atan2(wa, ua), math.asin(vb / V)), G


def moment_model(channel: str, x: np.ndarray, aux, beta: float | None = None) -> tuple[float, np.ndarray]:
    """Angular acceleration of one moment relation, ``Q (theta . phi)``, and its gradient ``(n,)``.

    ``moment_l``: p_dot = Q (l_0 + l_b beta + l_p p s + l_r r s + l_da da + l_dr dr), ``moment_n``
    r_dot alike with n_*, ``moment_m``: q_dot = Q (m_0 + m_N CN_m + m_q q s + m_de de), the
    measured CN_m standing in for alpha; ``aux`` as in :func:`measurement`. The air data enter as
    inputs: no gradient with respect to sideslip (module compat, "Moment relation").

    Args:
        channel: a key of :data:`MOMENT_RATE`.
        x: state ``(n,)`` with the moment parameters.
        aux: ``(Q, s, control, second input)``.
        beta: sideslip [rad] for the lateral relations; ``None``: from ``x``.
    """
    n = x.shape[0]
    qf, sc, control, second = aux[0], aux[1], aux[2], aux[3]
    gradient = np.zeros(n)
    if channel == "moment_m":
        phi_reg = np.array([1.0, second, x[Q] * sc, control])  # (4,) regressors
        theta = x[M0:M0 + 4]
        gradient[Q] = qf * theta[2] * sc
        gradient[M0:M0 + 4] = qf * phi_reg
        return qf * float(theta @ phi_reg), gradient
    if beta is None:
        beta = air_data(x)[0][2]
    i0 = L0 if channel == "moment_l" else N0
    phi_reg = np.array([1.0, beta, x[P] * sc, x[R] * sc, control, second])  # (6,) regressors
    theta = x[i0:i0 + 6]
    gradient[P] = qf * theta[2] * sc
    gradient[R] = qf * theta[3] * sc
    gradient[i0:i0 + 6] = qf * phi_reg
    return qf * float(theta @ phi_reg), gradient


def radio_height(x: np.ndarray, antenna) -> tuple[float, np.ndarray]:
    """Height above the ground of the point ``antenna`` (body axes from the CG [m], ``(3,)``: the
    aircraft config's ``radio_altimeter``, the main gear's contact point) and its gradient ``(n,)``.

    h_radio = h - (L_EB r)_down = h - (-sin(theta) r_x + sin(phi) cos(theta) r_y
    + cos(phi) cos(theta) r_z), with ``h`` the CG height (flat ground; Stevens, Lewis & Johnson,
    *Aircraft Control and Simulation*, 3rd ed., eq. 1.3-20 for L_EB). JSBSim's gear AGL
    (``gear/unit[i]/AGL-ft``) follows it to 1e-6 m.
    """
    rx, ry, rz = (float(v) for v in antenna)
    sf, cf = math.sin(x[PHI]), math.cos(x[PHI])
    st, ct = math.sin(x[THE]), math.cos(x[THE])
    down = -st * rx + sf * ct * ry + cf * ct * rz
    h = np.zeros(x.shape[0])
    h[H] = 1.0
    h[PHI] = -(cf * ct * ry - sf * ct * rz)
    h[THE] = -(-ct * rx - sf * st * ry - cf * st * rz)
    return x[H] - down, h


def measurement(channel: str, x: np.ndarray, aux: tuple[float, ...] = (0.0, 0.0)):
    """Predicted value of one channel and its gradient.

    Args:
        channel: one of :data:`MEASUREMENTS`.
        x: state ``(n,)``.
        aux: for ``a_y`` (side-force relation) ``(rudder dr [rad], k = rho S / (2 m) [1/m])``,
            for ``a_N`` (normal-force relation) ``(unused, k)``; for the moment relations
            ``moment_l``/``moment_n`` ``(Q [1/s^2], s = b / (2 V) [s], da, dr [rad])`` and
            ``moment_m`` ``(Q, s = cbar / (2 V), de, CN_m)`` (``CN_m = a_N / (qbar S / m)``, the
            normal-force coefficient the accelerometer measures) with ``Q = qbar S l / I`` of that
            axis (l = b or cbar) from the recorded air data; for ``h_radio`` the position of the
            radio altimeter's reference point ``(r_x, r_y, r_z, unused)`` [m] (:func:`radio_height`;
            two items or none: at the CG); unused otherwise.

    Returns: ``(y, h)`` with ``h (n,)`` = dy/dx.
    """
    n = x.shape[0]
    h = np.zeros(n)
    if channel in ("theta", "phi", "x_N", "y_E", "W_N", "W_E", "W_D"):
        i = {"theta": THE, "phi": PHI, "x_N": XN, "y_E": YE, "W_N": WN, "W_E": WE, "W_D": WD}[channel]
        h[i] = 1.0
        return x[i], h
    if channel == "h_radio":
        return radio_height(x, aux[:3] if len(aux) >= 3 else (0.0, 0.0, 0.0))
    if channel == "psi":
        # heading channel = psi + b_psi
        h[PSI] = h[BPS] = 1.0
        return x[PSI] + x[BPS], h
    L, dL = dcm(x[PHI], x[THE], x[PSI])
    uvw = x[U:W + 1]
    if channel in ("V_G", "drift", "hdot", "V_N", "V_E"):
        v_ned = L.T @ uvw
        J = np.zeros((3, n))  # d v_ned / dx
        J[:, U:W + 1] = L.T
        J[:, PHI:PSI + 1] = (uvw @ dL).T  # (3 NED, 3 angles)
        vn, ve = v_ned[0], v_ned[1]
        if channel == "V_N":
            return vn, J[0]
        if channel == "V_E":
            return ve, J[1]
        if channel == "hdot":
            return -v_ned[2], -J[2]
        s2 = vn * vn + ve * ve
        if channel == "V_G":
            vg = math.sqrt(s2)
            return vg, (vn * J[0] + ve * J[1]) / vg
        # drift = atan2(V_E, V_N) - psi   (track minus true heading)
        h = (vn * J[1] - ve * J[0]) / s2
        h[PSI] -= 1.0
        return math.atan2(ve, vn) - x[PSI], h
    (V, alpha, beta), G = air_data(x, L, dL)
    if channel == "V_a":
        return V, G[0]
    if channel == "alpha":
        # vane = alpha + b_alpha
        h = G[1].copy()
        h[BAL] = 1.0
        return alpha + x[BAL], h
    if channel == "a_y":
        # a_y,m = qbar S / m (CY0 + CYb beta + CYdr dr) + b_ay,  qbar S / m = k V^2
        dr, k = aux[0], aux[1]
        cy = x[CY0] + x[CYB] * beta + x[CYDR] * dr
        kv2 = k * V * V
        h = 2.0 * k * V * cy * G[0] + kv2 * x[CYB] * G[2]
        h[CY0], h[CYB], h[CYDR], h[BAY] = kv2, kv2 * beta, kv2 * dr, 1.0
        return kv2 * cy + x[BAY], h
    if channel == "a_N":
        # a_N,m = qbar S / m (CN0 + CNa alpha) + b_aN   (normal-force relation, CN0 a random walk)
        k = aux[1]
        cn = x[CN0] + x[CNA] * alpha
        kv2 = k * V * V
        h = 2.0 * k * V * cn * G[0] + kv2 * x[CNA] * G[1]
        h[CN0], h[CNA], h[BAN] = kv2, kv2 * alpha, 1.0
        return kv2 * cn + x[BAN], h
    if channel in MOMENT_RATE:
        # 0 = rate_dot - Q (theta . phi)   (pseudo-measurement; equation-error moment model,
        # Klein & Morelli 2006 sec. 5.1)
        model, gradient = moment_model(channel, x, aux, beta)
        h = -gradient
        h[MOMENT_RATE[channel]] += 1.0
        return x[MOMENT_RATE[channel]] - model, h
    raise ValueError(f"unknown measurement channel {channel!r}; expected one of {list(MEASUREMENTS)}")
