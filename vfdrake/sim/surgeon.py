"""SimulatedSurgeon: a hand holding the tool handle through a 6-D spring-damper."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import LeafSystem, ValueProducer

from vfdrake.config import HandParams, validated
from vfdrake.core.spatial import cross3_floats, quaternion_of_matrix, quaternion_rotation_vector
from vfdrake.sim.hand_motion import BandLimitedNoise
from vfdrake.systems.seed_source import require_seed, seed_of

# s: a tick this close before the grasp is at the grasp (t - t0 rounds: with t0 = 5 s the
# tick at 5.05 s is 0.04999999999999982 s after the start).
_TIME_TOLERANCE = 1e-9


class SimulatedSurgeon(LeafSystem):
    """A surgeon's hand pushing a plant body toward a moving hand target.

    The hand grasps body B at point G (``p_BG``, in B). Every ``config.period`` seconds it
    computes the spring-damper wrench that pulls G toward the hand target H of ``motion``
    (a ``vfdrake.sim.hand_motion.VoluntaryMotion``)::

        f   = K  (p_WH - p_WG)        + B  (v_WH - v_WG)
        tau = K_r rotvec(R_WH R_WG^T) + B_r (w_WH - w_WG)

    low-passes it with the hand's mechanical time constant ``mass / damping`` (the hand's
    mass, modelled as a first-order lag on the force), and adds physiological tremor
    (band-limited, ``config.tremor_band_hz``) and the slowly varying imprecision of a real
    hand (off-axis force and wrist torque, band ``config.imprecision_band_hz``). Tremor
    and imprecision are seeded functions of time, so runs repeat exactly: the seed is the
    optional ``seed`` input's (connect ``vfdrake.systems.seed_source.MakeSeedSource(seed)``
    and ``SetRandomContext`` draws a new one), or the constructor's ``seed`` while it is
    unconnected; the signals are a cache entry of the Context, rebuilt when the seed changes.
    The wrench is held between updates. Times are from the start t0, which the Simulator's
    initialization records (0 in a context never initialized): before t0 +
    ``config.grasp_time`` the hand does not touch the handle (zero wrench); its motion's time
    and the noise start at the grasp.

    .. pydrake_system::

        name: SimulatedSurgeon
        input_ports:
        - body_poses
        - body_spatial_velocities
        - X_WH (optional)
        - V_WH (optional)
        - seed (optional)
        output_ports:
        - applied_spatial_force
        - F_H_W

    Input ports:
        body_poses: abstract std::vector<RigidTransform>, X_WB of every body of the plant
            (the plant's ``body_poses`` output), m.
        body_spatial_velocities: abstract std::vector<SpatialVelocity>, V_WB of every body
            (the plant's ``body_spatial_velocities`` output), [rad/s; m/s] in W.
        X_WH: abstract RigidTransform, a live hand target H in W (m), e.g. moved by a user
            (``vfdrake.sim.live_hand_target``). Optional: when connected it replaces
            ``motion``; unconnected, the hand follows ``motion``.
        V_WH: 6-vector, the live target's twist [w (rad/s); v (m/s)] in W, read with X_WH
            (unconnected: zero).
        seed: 1-vector (optional), the tremor's and imprecision's seed (``seed_of``: integer
            part modulo 2**32), e.g. from ``MakeSeedSource``; unconnected: ``seed``.

    Output ports:
        applied_spatial_force: abstract std::vector<ExternallyAppliedSpatialForce>, one
            entry: the hand wrench on B at G, in W, for the plant's
            ``applied_spatial_force`` input.
        F_H_W: 6-vector, the same hand wrench [tau (N*m); f (N)] at G, in W (discrete
            state, for logging).
    """

    def __init__(self, body_index, p_BG, motion, config=None, seed=0):
        """Args:
            body_index: BodyIndex of the grasped body B in the plant.
            p_BG: grasp point G in B (3,), m.
            motion: VoluntaryMotion of the hand target H (its X_WH0 is the target's pose
                at t = 0, normally the grasp frame's pose X_WG at the start).
            config: HandParams (defaults if None).
            seed: seeds the tremor and imprecision signals while the ``seed`` input is
                unconnected, an integer in [0, 2**32).
        """
        super().__init__()
        self._config = validated(HandParams() if config is None else config, HandParams,
                                 "SimulatedSurgeon.config")
        p_BG = np.asarray(p_BG, dtype=float)
        if p_BG.shape != (3,):
            raise ValueError(f"p_BG must be a 3-vector in m, got shape {p_BG.shape}")
        self._body_index = BodyIndex(int(body_index))
        self._index = int(body_index)
        self._p_BG = p_BG
        self._motion = motion
        self._gains = _SpringDamperGains(self._config)
        require_seed(seed, "SimulatedSurgeon.seed")
        self._default_seed = int(seed)
        cfg = self._config
        self._lag = float(1.0 - np.exp(-cfg.period * cfg.damping / cfg.mass))

        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity.Zero()]))
        self._X_WH = self.DeclareAbstractInputPort("X_WH", AbstractValue.Make(RigidTransform()))
        self._V_WH = self.DeclareVectorInputPort("V_WH", 6)
        self._seed = self.DeclareVectorInputPort("seed", 1)
        self._noise = self.DeclareCacheEntry(
            "tremor + imprecision", ValueProducer(
                allocate=AbstractValue.Make(self._make_noise(self._default_seed)).Clone,
                calc=self._calc_noise), {self._seed.ticket()})
        self._spring_state = self.DeclareDiscreteState(6)
        self._wrench_state = self.DeclareDiscreteState(6)
        self._start = self.DeclareDiscreteState(1)  # t0, the start time
        self.DeclarePeriodicDiscreteUpdateEvent(cfg.period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._record_start)
        self.DeclareAbstractOutputPort(
            "applied_spatial_force",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_applied_force,
            prerequisites_of_calc={self.discrete_state_ticket(self._wrench_state)})
        self.DeclareStateOutputPort("F_H_W", self._wrench_state)

    def _make_noise(self, seed):
        """The tremor and imprecision signals of ``seed`` (one BandLimitedNoise)."""
        rng = np.random.default_rng(seed)
        cfg = self._config
        tremor = BandLimitedNoise(
            [cfg.tremor_torque_rms] * 3 + [cfg.tremor_force_rms] * 3, cfg.tremor_band_hz, 6, rng)
        imprecision = BandLimitedNoise(
            [cfg.wrist_torque_rms] * 3 + [cfg.off_axis_force_rms] * 3,
            cfg.imprecision_band_hz, 6, rng)
        return tremor + imprecision

    def _calc_noise(self, context, abstract_value):
        seed = (seed_of(self._seed.Eval(context)[0]) if self._seed.HasValue(context)
                else self._default_seed)
        abstract_value.set_value(self._make_noise(seed))

    def _record_start(self, context, discrete_state):
        """At initialization: the start time t0, while the hand has not pushed yet."""
        if not context.get_discrete_state(self._wrench_state).value().any():
            discrete_state.set_value(self._start, [context.get_time()])

    def _update(self, context, discrete_state):
        t = (context.get_time() - context.get_discrete_state(self._start).get_value()[0]
             - self._config.grasp_time)
        if t < -_TIME_TOLERANCE:
            return  # not holding the handle yet: the wrench stays zero
        R_WH, p_WH, V_WH = self._hand_target(context, t)
        spring = self._gains.wrench(R_WH, p_WH, V_WH, *self._grasp_frame(context))
        previous = context.get_discrete_state(self._spring_state).value().tolist()
        lag = self._lag
        lowpassed = np.array([x + lag * (f - x) for x, f in zip(previous, spring)])
        discrete_state.set_value(self._spring_state, lowpassed)
        discrete_state.set_value(self._wrench_state, lowpassed + self._noise.Eval(context)(t))

    def _grasp_frame(self, context):
        """(R_WG (3, 3) array, p_WG (3 floats, m), V_WG [w; v] (6 floats, rad/s; m/s)): the
        grasp frame G's rotation, position and twist in W (G has B's orientation)."""
        X_WB = self._poses.Eval(context)[self._index].GetAsMatrix34()  # [R_WB p_WB]
        V_WB = self._velocities.Eval(context)[self._index].get_coeffs().tolist()
        R_WB = X_WB[:, :3]  # the layout (column-major) of rotation().matrix(): the same sums
        p_BG_W = (R_WB @ self._p_BG).tolist()
        w_WB = V_WB[:3]
        v_WG = [v + c for v, c in zip(V_WB[3:], cross3_floats(w_WB, p_BG_W))]
        p_WG = [p + d for p, d in zip(X_WB[:, 3].tolist(), p_BG_W)]
        return R_WB, p_WG, w_WB + v_WG

    def _hand_target(self, context, t):
        """(R_WH (3, 3) array, p_WH (3 floats), V_WH (6 floats)) at trial time t: the X_WH /
        V_WH inputs if X_WH is connected, else ``motion``'s."""
        if not self._X_WH.HasValue(context):
            return self._motion.pose_and_twist_floats(t)
        X_WH = self._X_WH.Eval(context).GetAsMatrix34()
        V_WH = self._V_WH.Eval(context).tolist() if self._V_WH.HasValue(context) else [0.0] * 6
        return X_WH[:, :3], X_WH[:, 3].tolist(), V_WH

    def _calc_applied_force(self, context, output):
        F = context.get_discrete_state(self._wrench_state).value()
        force = ExternallyAppliedSpatialForce()
        force.body_index, force.p_BoBq_B = self._body_index, self._p_BG
        force.F_Bq_W = SpatialForce(F)
        output.set_value([force])


class _SpringDamperGains:
    """The hand's 6-D spring-damper: wrench [tau; f] pulling frame G toward frame H."""

    def __init__(self, config):
        self._stiffness = [float(config.rotational_stiffness)] * 3 + [float(config.stiffness)] * 3
        self._damping = [float(config.rotational_damping)] * 3 + [float(config.damping)] * 3

    def wrench(self, R_WH, p_WH, V_WH, R_WG, p_WG, V_WG) -> list[float]:
        """Rotations as 3x3 arrays, positions (3 floats) and twists [w; v] (6 floats), all in
        W; returns the wrench (6 floats)."""
        displacement = [*quaternion_rotation_vector(quaternion_of_matrix((R_WH @ R_WG.T).tolist())),
                        *(h - g for h, g in zip(p_WH, p_WG))]
        return [k * d + b * (h - g) for k, d, b, h, g
                in zip(self._stiffness, displacement, self._damping, V_WH, V_WG)]
