"""Wrench estimation from joint torques: the momentum observer's discrete step and the TCP
wrench through the damped pseudo-inverse of J^T. Pure numpy (used by
``vfdrake.systems.sensing.ExternalWrenchObserver``).

The generalised-momentum observer (De Luca & Mattone 2003; Haddadin, De Luca & Albu-Schaeffer,
IEEE T-RO 2017, sec. 4): with p = M(q) v and the arm's dynamics
``M v' + C(q, v) v = tau_g(q) + tau + tau_d(v) + tau_ext`` (tau_g gravity, tau the measured
joint torques, tau_d joint damping, Drake's signs: every term on the right is a generalised
force acting on the arm), the residual

    r(t) = K_O (p(t) - p(0) - integral_0^t (tau + C^T v + tau_g + tau_d + r) ds)

obeys ``r' = K_O (tau_ext - r)``: a first-order filter of the external torque with time
constant 1/K_O, without the joint accelerations. ``p' = C^T v + tau_g + tau + tau_d +
tau_ext`` because Mdot = C + C^T. Discretised over one sample period h (from sample k to
k + 1), the momentum balance reads ``integral (M v' + C v) dt = M_k (v_{k+1} - v_k) + h C_k
v_k`` to first order (the C^T v term is the momentum's change through M(q), Mdot v, taken by
the increment of M instead of by dM/dq); this is exactly how a discrete (semi-implicit
Euler) plant such as Drake's advances v, so at the plant's own step the balance closes to
rounding. ``momentum_torque`` is that per-sample external torque and ``filter_step`` the
exact (zero-order-hold) discretisation of ``r' = K_O (tau_ext - r)``.
"""

import math

import numpy as np

from vfdrake.core.velocity_solver import damping_squared


def filter_coefficient(gain: float, period: float) -> float:
    """``1 - exp(-K_O h)``: the share of the new sample the residual takes per period, for
    the observer gain ``gain`` (1/s) and the sample period ``period`` (s); stable for any
    K_O > 0."""
    return 1.0 - math.exp(-gain * period)


def momentum_torque(M_k, v_k, v_next, bias_k, tau, damping_torque, period) -> np.ndarray:
    """The external generalised force that closes the momentum balance over one period:
    ``M_k (v_next - v_k) / h - tau - bias_k - damping_torque``.

    Args:
        M_k: (n, n) mass matrix at the previous sample (kg m^2, kg).
        v_k, v_next: (n,) generalised velocities at the previous and the current sample.
        bias_k: (n,) ``tau_g - C v`` at the previous sample (N m, N).
        tau: (n,) the measured joint torques over the period, as generalised forces.
        damping_torque: (n,) the joint damping force ``-D v`` (Drake's discrete plant takes
            it at the new velocity).
        period: h, s.
    """
    return M_k @ (v_next - v_k) / period - tau - bias_k - damping_torque


def filter_step(r, sample, coefficient) -> np.ndarray:
    """The residual after one period: ``r + coefficient (sample - r)``."""
    return r + coefficient * (sample - r)


def wrench_from_joint_torque(J, tau_ext, threshold: float, max_damping: float) -> np.ndarray:
    """The wrench F (6, [tau; f]) with ``J^T F ~= tau_ext``: ``(J J^T + lambda^2 I)^-1 J
    tau_ext``, the least-squares solution (exact for n = 6 and, for n > 6, whenever tau_ext
    comes from a wrench at the Jacobian's point), damped as ``damping_squared`` says near a
    singularity so that it stays bounded. The part of tau_ext outside the range of J^T (a
    push on the elbow of a 7-DOF arm, in its null space) is dropped.

    Args:
        J: (6, n) the spatial-velocity Jacobian of the point, in W (rotational rows first).
        tau_ext: (n,) external generalised force.
        threshold, max_damping: the damping rule (SI, mixed rad and m rows, as J).
    """
    JJt = J @ J.T
    eigenvalues, E = np.linalg.eigh(JJt)  # J J^T = E diag(s_i^2) E^T
    denominators = eigenvalues + damping_squared(math.sqrt(max(eigenvalues[0], 0.0)),
                                                 threshold, max_damping)
    if denominators[0] <= 0.0:
        return np.zeros(6)  # singular and undamped: no estimate
    return E @ ((E.T @ (J @ tau_ext)) / denominators)
