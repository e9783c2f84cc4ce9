"""The admittance laws of the paper (eqs. 6, 7, 15-18) and the hybrid switch, as pure numpy.

Every vector is at the TCP C in W, Drake order: wrench ``gamma = [tau; f]``, error
``e_V = [e_Vr; e_Vp]``, twist ``V = [w; v]``. The compensator systems are thin wrappers.
"""

import enum
import math
import operator

import numpy as np

from vfdrake.core.checks import gain_vector


class CompensationMode(enum.IntEnum):
    """What HybridCompensator is doing, on its ``mode`` port."""

    AUTONOMOUS = 0
    MANUAL = 1


# The codes as ints for the per-tick switch (reading an IntEnum member costs microseconds).
AUTONOMOUS = int(CompensationMode.AUTONOMOUS)
MANUAL = int(CompensationMode.MANUAL)

# The rotational and the translational block of a 6-vector (manual_coupling="per_type").
_BLOCKS = (slice(0, 3), slice(3, 6))


class AdmittanceLaw:
    """``V = A C_U (P_U + C_V P_V) gamma (+ k_V e_V)`` and its manual variant (eqs. 15-17).

    Args:
        params: a checked vfdrake.config.AdmittanceParams. Per-component gains are diagonal in
            the TCP frame (eq. 7)
            and are rotated into W with R_WC every call; gains equal within the rotational
            and within the translational block need no R_WC.
    """

    def __init__(self, params):
        self.params = params
        self._A = params.admittance()
        self._weights = params.error_weights()
        self._weighted_A = self._weights * self._A
        self._c_U = self._tcp_gain(gain_vector("c_U", params.c_U, high=1.0))
        self._c_V = self._tcp_gain(gain_vector("c_V", params.c_V, high=1.0))
        self._k_V = self._tcp_gain(gain_vector("k_V", params.k_V))
        self._per_type = params.manual_coupling == "per_type"
        self.needs_tcp_rotation = any(g[1] for g in (self._c_U, self._c_V, self._k_V))
        # (c_U, c_V, weights) as lists of floats when the guidance gains need no R_WC: then
        # the manual law ends on floats too (the same elementwise operations as in numpy).
        self._manual_gains = None if self._c_U[1] or self._c_V[1] else tuple(
            array.tolist() for array in (self._c_U[0], self._c_V[0], self._weights))

    @staticmethod
    def _tcp_gain(diagonal):
        """(diagonal, needs_rotation): a gain equal on each 3-block commutes with rotations,
        so it applies in W as it is; others are diagonal in the TCP frame only."""
        return diagonal, bool(np.ptp(diagonal[:3]) > 0 or np.ptp(diagonal[3:]) > 0)

    @staticmethod
    def _gain(gain, R_WC, vector):
        """The gain, diagonal in the TCP frame, applied to a vector in W."""
        diagonal, needs_rotation = gain
        if not needs_rotation:
            return diagonal * vector
        result = np.empty(6)
        result[:3] = R_WC @ (diagonal[:3] * (R_WC.T @ vector[:3]))
        result[3:] = R_WC @ (diagonal[3:] * (R_WC.T @ vector[3:]))
        return result

    def _guide(self, x_along_U, x_along_V, R_WC):
        """C_U (P_U x + C_V P_V x), the guidance law (eqs. 6-7), from x's parts in U and V."""
        return self._gain(self._c_U, R_WC, x_along_U + self._gain(self._c_V, R_WC, x_along_V))

    def guidance(self, gamma, P_U, P_V, R_WC=None):
        """Eqs. 6-7: the guided free twist ``A C_U (P_U + C_V P_V) gamma``."""
        x = self._A * gamma
        return self._guide(P_U @ x, P_V @ x, R_WC)

    def correction(self, e_V, R_WC=None):
        """The autonomous correction ``k_V e_V`` of eq. 18."""
        return self._gain(self._k_V, R_WC, e_V)

    def autonomous(self, gamma, P_U, P_V, e_V, R_WC=None):
        """Eq. 18: guidance of the free twist ``A gamma`` plus ``k_V e_V`` (k_V = 0: eq. 6)."""
        return self.guidance(gamma, P_U, P_V, R_WC) + self.correction(e_V, R_WC)

    def _redirected(self, x, error, x_along_U):
        """Eqs. 15-17 on one weighted push ``x``, its error and ``x_along_U = P_U x`` (lists of
        floats: the 6-vectors, or one 3-D block of each): (the part of the effective push
        along D_e, the effective push gamma_e), as lists of floats."""
        k_d = self.params.k_d
        push = k_d * math.sqrt(_dot(x, x))
        direction = [(1.0 - k_d) * u + push * e for u, e in zip(x_along_U, error)]  # eq. 15
        x_effective = x_along_U if _dot(error, x) < 0.0 else x  # eq. 17
        norm_squared = _dot(direction, direction)
        if norm_squared > 1e-24:
            # P_Ue x = D_e (D_e . x) / |D_e|^2 for the single direction D_e (eq. 16, P_Ve =
            # I - P_Ue)
            scale = _dot(direction, x_effective) / norm_squared
            return [d * scale for d in direction], x_effective
        return [0.0] * len(x), x_effective

    def manual(self, gamma, P_U, e_V, R_WC=None):
        """Eqs. 15-17 in the weighted metric (AdmittanceParams docstring): the push redirected
        toward U along e_V, with pushes that increase the error (eq. 17) filtered out; on the
        whole 6-vector, or per 3-D block with ``manual_coupling="per_type"``. P_U x in numpy,
        the rest on Python floats (cheaper than numpy on 3- and 6-vectors)."""
        x = self._weighted_A * gamma
        error = (self._weights * e_V).tolist()
        if self._per_type:
            along_Ue, x_effective = [], []
            for block in _BLOCKS:
                along, effective = self._redirected(
                    x[block].tolist(), error[block], (P_U[block, block] @ x[block]).tolist())
                along_Ue += along
                x_effective += effective
        else:
            along_Ue, x_effective = self._redirected(x.tolist(), error, (P_U @ x).tolist())
        if self._manual_gains is not None:  # C_U (P_Ue x + C_V P_Ve x) / W, elementwise
            return np.array([c_U * (u + c_V * (effective - u)) / w for c_U, c_V, w, u, effective
                             in zip(*self._manual_gains, along_Ue, x_effective)])
        along_Ue = np.array(along_Ue)
        return self._guide(along_Ue, np.array(x_effective) - along_Ue, R_WC) / self._weights

    def weighted_error_norm(self, e_V):
        """|W e_V|, the error in units of manual_error_length / manual_error_angle."""
        weighted = self._weights * e_V
        return math.sqrt(weighted @ weighted)

    def next_mode(self, mode, e_V):
        """The hybrid switch with hysteresis (paper sec. 6), on int CompensationMode codes:
        manual above hybrid_manual_above, autonomous below hybrid_autonomous_below, else
        ``mode`` unchanged."""
        error = self.weighted_error_norm(e_V)
        if error > self.params.hybrid_manual_above:
            return MANUAL
        if error < self.params.hybrid_autonomous_below:
            return AUTONOMOUS
        return mode


def _dot(a, b) -> float:
    """``sum a_i b_i`` over lists of floats, in index order (numpy's ``a @ b`` within
    rounding: its order depends on the CPU's BLAS kernel)."""
    return sum(map(operator.mul, a, b))

