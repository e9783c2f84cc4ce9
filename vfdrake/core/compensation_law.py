"""The public interface of a compensation law: a pure function object from the fixture's
quantities at one controller tick to the commanded twist, and the paper's two laws in it.

A law is what a user writes to add a compensation (README, "Extending vfdrake"): a
``CompensationLaw`` subclass with a ``twists`` method. The controller's compensator system
(``vfdrake.systems.controller.law_compensator.LawCompensator``) wraps it; the law sees numpy
arrays only, never a Context or a port, and keeps no state between calls.

Every vector is at the TCP C in W, Drake order (rotation first).
"""

import abc

import numpy as np

from vfdrake.core.admittance import AdmittanceLaw

NO_CORRECTION = np.zeros(6)
"""The correction of a law under which the robot never moves on its own."""


class CompensationLaw(abc.ABC):
    """A compensation law: ``twists(wrench, P_U, P_V, e_V, R_WC)`` -> ``(V_WC_command,
    V_WC_correction)``.

    Attributes (class or instance):
        needs_tcp_rotation: whether ``twists`` reads R_WC (per-component gains in the TCP
            frame, eq. 7); otherwise R_WC is None and the ``X_WC`` input may stay
            unconnected. Default False.
        zero_correction: whether the correction is always zero (the robot moves only while
            pushed); the system then evaluates the law once per tick for the command alone.
            Default False.
    """

    needs_tcp_rotation: bool = False
    zero_correction: bool = False

    @abc.abstractmethod
    def twists(self, wrench: np.ndarray, P_U: np.ndarray, P_V: np.ndarray, e_V: np.ndarray,
               R_WC: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """The commanded twist of C and the part of it the robot makes on its own.

        Args:
            wrench: (6,) gamma = [tau (N*m); f (N)] the hand applies at C, in W.
            P_U, P_V: (6, 6) projections onto the preferred and the deviation directions.
            e_V: (6,) deviation error along V, [rad; m], in W.
            R_WC: (3, 3) the TCP's rotation in W if ``needs_tcp_rotation``, else None.

        Returns:
            ``(V_WC_command, V_WC_correction)``, each (6,) [rad/s; m/s] at C in W; the
            correction (the robot's own motion, capped separately by the safety rules) is a
            part of the command.
        """


class AutonomousLaw(CompensationLaw):
    """Eq. 18, ``A C_U (P_U + C_V P_V) gamma + k_V e_V``; with k_V = 0 eq. 6 ("none").

    Args:
        params: a checked vfdrake.config.AdmittanceParams.
    """

    def __init__(self, params):
        self.admittance = AdmittanceLaw(params)
        self.needs_tcp_rotation = self.admittance.needs_tcp_rotation

    def twists(self, wrench, P_U, P_V, e_V, R_WC):
        correction = self.admittance.correction(e_V, R_WC)
        return self.admittance.guidance(wrench, P_U, P_V, R_WC) + correction, correction


class ManualLaw(CompensationLaw):
    """Eqs. 15-17 (after Bettini): the push redirected toward the fixture; no correction.

    Args:
        params: a checked vfdrake.config.AdmittanceParams.
    """

    zero_correction = True

    def __init__(self, params):
        self.admittance = AdmittanceLaw(params)
        self.needs_tcp_rotation = self.admittance.needs_tcp_rotation

    def twists(self, wrench, P_U, P_V, e_V, R_WC):
        return self.admittance.manual(wrench, P_U, e_V, R_WC), NO_CORRECTION
