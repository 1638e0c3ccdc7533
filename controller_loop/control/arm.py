"""Arm controller: inverse-dynamics torque tracking of velocity references, position mode for
HAL and placement (paper Sec. III-E).

VELOCITY references (torque mode): the reference joint velocities are integrated to position
references and numerically differentiated then low-passed (first order, ``accel_cutoff_hz``)
to acceleration references. The torques are pinocchio's inverse dynamics (RNEA) at the
measured state with the reference acceleration plus a PD on the position and velocity errors,

    tau = RNEA(q, qd, qdd_ref) + M(q) (Kp (q_ref - q) + Kd (qd_ref - qd)),

computed as one RNEA call with the PD acceleration added to ``qdd_ref`` (the PD in acceleration
units scaled by the joint-space inertia, so one natural frequency fits every joint), then
clamped to the URDF torque limits. Gravity is the apparent gravity in ``base_link`` (the
negated specific force of the base IMU), which is what a fixed-base model of an arm on an
accelerating or tilted base feels.

POSITION references (position mode, drives servo the joint angles): the target is the mission's
position, extrapolated with its velocity reference over the reference's age when one is given,
clamped to the joint limits and rate limited to the URDF velocity limits. HOLD keeps the
position captured when the arm entered HOLD.

Every command is finite and within the URDF limits (position, velocity, torque): a non-finite
input falls back to holding the last finite target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from controller_loop.can.nodes import ArmMode
from controller_loop.mission import ArmRefMode
from waco_tools.robot.description import ARM_CONTINUOUS, RobotDescription
from waco_tools.robot.kinematics import ArmKinematics

F64 = NDArray[np.float64]

CONTINUOUS_POSITION_LIMIT_RAD = 200.0  # the DBC's multi-turn range of continuous joints


@dataclass(frozen=True)
class ArmControlConfig:
    """Arm controller parameters: PD natural frequency [rad/s] and damping ratio per joint."""

    natural_frequency_rad_s: float = 25.0
    damping_ratio: float = 1.0
    accel_cutoff_hz: float = 15.0
    # position references are kept this far inside the revolute joints' limits
    limit_margin_rad: float = 0.005
    # at most this error is fed to the PD (a large error would saturate the torques)
    max_position_error_rad: float = 0.2


class ArmCommand(NamedTuple):
    """One arm setpoint: the drives' mode and six values (rad, rad/s or N m)."""

    mode: ArmMode
    values: tuple[float, float, float, float, float, float]


class ArmController:
    """Torque-mode tracking of velocity references, position mode for POSITION and HOLD."""

    def __init__(
        self,
        description: RobotDescription,
        config: ArmControlConfig,
        kinematics: ArmKinematics | None = None,
    ) -> None:
        import pinocchio as pin

        self._pin = pin
        self.config = config
        self.kin = kinematics or ArmKinematics()
        cont = np.asarray(ARM_CONTINUOUS)
        m = config.limit_margin_rad
        self.lower_rad = np.where(
            cont, -CONTINUOUS_POSITION_LIMIT_RAD, description.arm_lower_rad + m
        )
        self.upper_rad = np.where(
            cont, CONTINUOUS_POSITION_LIMIT_RAD, description.arm_upper_rad - m
        )
        self.v_limit_rad_s = np.asarray(description.arm_velocity_limit_rad_s, dtype=float)
        self.tau_limit_nm = np.asarray(description.arm_effort_limit_nm, dtype=float)
        self._lower = self.lower_rad.tolist()
        self._upper = self.upper_rad.tolist()
        self._vlim = self.v_limit_rad_s.tolist()
        w = config.natural_frequency_rad_s
        self.kp_per_s2 = w * w
        self.kd_per_s = 2.0 * config.damping_ratio * w
        self.mode: ArmRefMode | None = None
        self.q_ref = np.zeros(6)
        self.v_ref = np.zeros(6)
        self.a_ref = np.zeros(6)
        self.q_target = np.zeros(6)  # last position-mode target
        self._v_prev = np.zeros(6)
        # pinocchio's configuration: an angle per revolute joint, (cos, sin) per continuous one
        model = self.kin.model
        self._nq = model.nq
        self._q_slots = [(int(model.joints[k].idx_q), bool(cont[k - 1])) for k in range(1, 7)]
        self.nonfinite_inputs = 0

    # ------------------------------------------------------------------ modes
    def reset(self, q_meas_rad: F64) -> None:
        """Start holding the measured position (first feedback, or after a fault)."""
        self.mode = ArmRefMode.HOLD
        self.q_target = self._clamp_q(np.asarray(q_meas_rad, dtype=float))
        self.q_ref = self.q_target.copy()
        self.v_ref[:] = 0.0
        self.a_ref[:] = 0.0
        self._v_prev[:] = 0.0

    def _enter(self, mode: ArmRefMode, q_meas: F64) -> None:
        if mode is ArmRefMode.HOLD:
            # hold where the arm was being sent, not where it sagged to
            src = self.q_ref if self.mode is ArmRefMode.VELOCITY else self.q_target
            self.q_target = self._clamp_q(src.copy())
        elif mode is ArmRefMode.VELOCITY:
            self.q_ref = self._clamp_q(q_meas.copy())
            self._v_prev[:] = 0.0
            self.a_ref[:] = 0.0
        elif self.mode is ArmRefMode.VELOCITY:  # POSITION after VELOCITY: from the reference
            self.q_target = self._clamp_q(self.q_ref.copy())
        self.mode = mode

    def _clamp_q(self, q: F64) -> F64:
        return _clip(q, self.lower_rad, self.upper_rad)

    # ------------------------------------------------------------------ update
    def update(
        self,
        dt_s: float,
        mode: ArmRefMode,
        q_meas_rad: F64,
        v_meas_rad_s: F64,
        gravity_base_m_s2: F64,
        *,
        position_ref_rad: F64 | None = None,
        velocity_ref_rad_s: F64 | None = None,
        ref_age_s: float = 0.0,
    ) -> ArmCommand:
        """The arm setpoint for this cycle (see module docstring); inputs in the encoder frame."""
        if self.mode is None:
            self.reset(q_meas_rad)
        if not (_finite(q_meas_rad) and _finite(v_meas_rad_s)):
            self.nonfinite_inputs += 1
            mode = ArmRefMode.HOLD
        if mode is ArmRefMode.POSITION and not _finite(position_ref_rad):
            mode = ArmRefMode.HOLD
        if mode is ArmRefMode.VELOCITY and not _finite(velocity_ref_rad_s):
            mode = ArmRefMode.HOLD
        if mode is not self.mode:
            self._enter(mode, q_meas_rad)
        dt = dt_s if math.isfinite(dt_s) and dt_s > 0.0 else 0.0
        if mode is ArmRefMode.HOLD:
            return ArmCommand(ArmMode.POSITION, _as6(self.q_target))
        if mode is ArmRefMode.POSITION:
            assert position_ref_rad is not None
            values = self._position_target(dt, position_ref_rad, velocity_ref_rad_s, ref_age_s)
            self.q_target = np.array(values)
            return ArmCommand(ArmMode.POSITION, values)
        assert velocity_ref_rad_s is not None
        tau = self._torques(dt, q_meas_rad, v_meas_rad_s, velocity_ref_rad_s, gravity_base_m_s2)
        if tau is None:  # cannot happen with finite inputs; never send it, hold instead
            self.nonfinite_inputs += 1
            self._enter(ArmRefMode.HOLD, q_meas_rad)
            return ArmCommand(ArmMode.POSITION, _as6(self.q_target))
        return ArmCommand(ArmMode.TORQUE, _as6(tau))

    def _position_target(
        self, dt: float, q_ref: F64, v_ref: F64 | None, ref_age_s: float
    ) -> tuple[float, float, float, float, float, float]:
        """The reference (extrapolated by v_ref over its age, at most 1 s), moved at most the
        velocity limit times dt from the last target, inside the limits. Six plain floats:
        cheaper than numpy at this size."""
        age = min(ref_age_s, 1.0) if ref_age_s > 0.0 and _finite(v_ref) else 0.0
        q = q_ref.tolist()
        v = v_ref.tolist() if age > 0.0 and v_ref is not None else [0.0] * 6
        last = self.q_target.tolist()
        lower, upper, vlim = self._lower, self._upper, self._vlim
        out = [0.0] * 6
        for i in range(6):
            vmax = vlim[i]
            vi = v[i]
            target = q[i] + (-vmax if vi < -vmax else (vmax if vi > vmax else vi)) * age
            lo, hi = last[i] - vmax * dt, last[i] + vmax * dt
            target = lo if target < lo else (hi if target > hi else target)
            out[i] = lower[i] if target < lower[i] else (upper[i] if target > upper[i] else target)
        return (out[0], out[1], out[2], out[3], out[4], out[5])

    def _torques(self, dt: float, q: F64, qd: F64, v_in: F64, g_base: F64) -> F64 | None:
        """Velocity references integrated, differentiated and low-passed; RNEA + PD torques.

        One pass over the six joints in plain floats (numpy's per-call cost on 6-vectors was
        ~30 of the ~47 us this took): the same arithmetic, in the same order, as vectors."""
        lower, upper, vlim = self._lower, self._upper, self._vlim
        q_ref, v_prev, a_ref = self.q_ref.tolist(), self._v_prev.tolist(), self.a_ref.tolist()
        q_meas, qd_meas, v_cmd = q.tolist(), qd.tolist(), v_in.tolist()
        alpha = 1.0 - math.exp(-2.0 * math.pi * self.config.accel_cutoff_hz * dt) if dt > 0 else 0.0
        e_max, kp, kd = self.config.max_position_error_rad, self.kp_per_s2, self.kd_per_s
        a_cmd = [0.0] * 6
        for i in range(6):
            lim = vlim[i]
            v = v_cmd[i]
            v = -lim if v < -lim else (lim if v > lim else v)
            q_next = q_ref[i] + v * dt
            # at a position limit the reference stops (no velocity pushing outward)
            if q_next < lower[i]:
                v, q_next = 0.0, lower[i]
            elif q_next > upper[i]:
                v, q_next = 0.0, upper[i]
            q_ref[i] = q_next
            if dt > 0.0:
                a_ref[i] += alpha * ((v - v_prev[i]) / dt - a_ref[i])
            v_prev[i] = v
            e = q_next - q_meas[i]
            e = -e_max if e < -e_max else (e_max if e > e_max else e)
            a_cmd[i] = a_ref[i] + kp * e + kd * (v - qd_meas[i])
        self.q_ref = np.array(q_ref)
        self.a_ref = np.array(a_ref)
        self._v_prev = np.array(v_prev)
        self.v_ref = self._v_prev.copy()
        pin = self._pin
        qp = [0.0] * self._nq
        for qi, (slot, continuous) in zip(q_meas, self._q_slots, strict=True):
            if continuous:
                qp[slot], qp[slot + 1] = math.cos(qi), math.sin(qi)
            else:
                qp[slot] = qi
        model = self.kin.model
        g = np.asarray(g_base, dtype=float)
        model.gravity.linear = g if _finite(g) else np.array([0.0, 0.0, -9.81])
        tau = np.asarray(
            pin.rnea(model, self.kin.data, np.array(qp), qd, np.array(a_cmd)), dtype=float
        )
        if not _finite(tau):
            return None
        return _clip(tau, -self.tau_limit_nm, self.tau_limit_nm)


def _finite(x: F64 | None) -> bool:
    """Not None and every element finite (one reduction: NaN or inf propagate into the sum)."""
    return x is not None and math.isfinite(float(np.add.reduce(x, axis=None)))


def _clip(x: F64, lo: F64 | float, hi: F64 | float) -> F64:
    """Elementwise clip; np.minimum/np.maximum are ~4x cheaper than np.clip on 6 values."""
    return np.minimum(np.maximum(x, lo), hi)


def _as6(x: F64) -> tuple[float, float, float, float, float, float]:
    a = x.tolist()
    return (a[0], a[1], a[2], a[3], a[4], a[5])
