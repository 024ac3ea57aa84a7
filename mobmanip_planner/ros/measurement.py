"""Measurements for the planner node: ``/joint_states`` (+ ``odom``) -> (q, q_dot), plausible only.

:func:`base_from_odometry` turns a ``nav_msgs/Odometry`` into the platform's
(x, y, theta) and their rates (the twist is in the child frame, ``base_link``, as REP 105 says).
:class:`Plausibility` decides whether a measurement can be true of a real robot (issue 12):

* every position within the joint limits widened by ``limit_margin`` (unlimited coordinates
  within +-``position_bound``),
* every velocity within +-``max_speed`` (m/s, rad/s),
* no jump: each position moves at most ``max_speed * dt + jump_margin`` from the previous
  measurement that passed the first two tests, when that one is younger than ``fresh_s``
  (a new source after a silence, e.g. a restarted plant, starts afresh).

A measurement that fails is not used for control: the planner (``core/planning/supervision.py``)
holds (``fault`` with the reason) and resumes after ``resume_after_s`` of plausible measurements.
:class:`MeasurementStream` keeps what the node knows of its measurements for the step's input.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..core.planning.step_io import Measured as StepMeasured
from .conversions import InputError, measurement_from_joint_state


@dataclass(frozen=True)
class Measurement:
    q: np.ndarray
    q_dot: np.ndarray
    t: float  # receive time, time.monotonic()
    stamp: float | None = None  # header stamp, s (the sender's clock); None when it is zero


def stamp_of(msg) -> float | None:
    """A message's header stamp in s (None when it is zero)."""
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec or None


def yaw_of(qx: float, qy: float, qz: float, qw: float) -> float:
    """Heading about z of a unit quaternion (x, y, z, w)."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def base_from_odometry(msg) -> tuple[np.ndarray, np.ndarray]:
    """((x, y, theta), (x_dot, y_dot, theta_dot)) of a nav_msgs/Odometry, world-frame rates.

    Raises ValueError for a non-finite pose or twist, or a quaternion far from unit length.
    """
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    values = (p.x, p.y, o.x, o.y, o.z, o.w, v.x, v.y, w.z)
    if not all(math.isfinite(x) for x in values):
        raise ValueError("odom: non-finite pose or twist")
    norm = math.sqrt(o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w)
    if not 0.9 < norm < 1.1:
        raise ValueError(f"odom: orientation quaternion of norm {norm:.3g} is not a rotation")
    theta = yaw_of(o.x / norm, o.y / norm, o.z / norm, o.w / norm)
    c, s = math.cos(theta), math.sin(theta)
    pose = np.array([p.x, p.y, theta])
    rates = np.array([c * v.x - s * v.y, s * v.x + c * v.y, w.z])
    return pose, rates


class Plausibility:
    """Checks of one robot's measurements (module docstring); ``check`` returns '' or the reason."""

    def __init__(
        self,
        names,
        q_min,
        q_max,
        limit_margin: float = 0.1,
        max_speed: float = 200.0,
        jump_margin: float = 0.05,
        position_bound: float = 1e4,
        fresh_s: float = 0.5,
    ):
        self.names = tuple(names)
        self.q_min = np.asarray(q_min, dtype=float)
        self.q_max = np.asarray(q_max, dtype=float)
        finite_lo, finite_hi = np.isfinite(self.q_min), np.isfinite(self.q_max)
        self.lo = np.where(finite_lo, self.q_min - limit_margin, -position_bound)
        self.hi = np.where(finite_hi, self.q_max + limit_margin, position_bound)
        # wheel angles grow without bound: only their speed and jumps are checked
        self.lo = np.where(~finite_lo & ~finite_hi & _wheel_mask(self.names), -np.inf, self.lo)
        self.hi = np.where(~finite_lo & ~finite_hi & _wheel_mask(self.names), np.inf, self.hi)
        self.max_speed = float(max_speed)
        self.jump_margin = float(jump_margin)
        self.fresh_s = float(fresh_s)
        self._last: Measurement | None = None

    def check(self, m: Measurement) -> str:
        outside = np.flatnonzero((m.q < self.lo) | (m.q > self.hi))
        if outside.size:
            i = int(outside[0])
            return (
                f"implausible measurement: {self.names[i]} = {m.q[i]:.6g} is beyond its limits "
                f"[{self.lo[i]:.6g}, {self.hi[i]:.6g}] (limits widened by the margin)"
            )
        fast = np.flatnonzero(np.abs(m.q_dot) > self.max_speed)
        if fast.size:
            i = int(fast[0])
            return (
                f"implausible measurement: velocity of {self.names[i]} = {m.q_dot[i]:.6g} exceeds "
                f"{self.max_speed:g} (physical bound)"
            )
        last, self._last = self._last, m
        if last is not None and 0.0 <= m.t - last.t <= self.fresh_s:
            # the time between the two measurements: their stamps when both have one (messages
            # delayed in transit arrive close together), else their arrival times
            dt = m.stamp - last.stamp if m.stamp is not None and last.stamp is not None else m.t - last.t
            dt = max(dt, m.t - last.t, 1e-3) if dt >= 0 else max(m.t - last.t, 1e-3)
            allowed = self.max_speed * dt + self.jump_margin
            jump = np.abs(m.q - last.q)
            big = np.flatnonzero(jump > allowed)
            if big.size:
                i = int(big[0])
                return (
                    f"implausible measurement: {self.names[i]} jumped by {jump[i]:.6g} in "
                    f"{dt:.3f} s (at most {allowed:.3g})"
                )
        return ""


def _wheel_mask(names) -> np.ndarray:
    return np.array(["wheel" in n for n in names])


class OdometryHistory:
    """The latest odometry, to pair each ``joint_states`` with the base pose measured at the same
    instant, by header stamp (as message_filters' ApproximateTime does): a base pose from one
    instant and joints from another make a state no robot was in (live, joints relayed late
    next to prompt odometry made the planner re-plan 18 times and never settle)."""

    def __init__(self, depth: int = 50, max_gap_s: float = 0.05):
        self._items: deque = deque(maxlen=depth)
        self.max_gap_s = float(max_gap_s)

    def add(self, stamp: float | None, pose: np.ndarray, rates: np.ndarray) -> None:
        self._items.append((stamp, pose, rates))

    def at(self, stamp: float | None):
        """(pose, rates) measured nearest to ``stamp`` (within ``max_gap_s``), else the latest;
        None before any odometry."""
        if not self._items:
            return None
        if stamp is not None:
            gap, pose, rates = min(
                ((abs(s - stamp), p, r) for s, p, r in self._items if s is not None),
                default=(math.inf, None, None),
                key=lambda item: item[0],
            )
            if gap <= self.max_gap_s:
                return pose, rates
        return self._items[-1][1], self._items[-1][2]


class MeasurementStream:
    """What the planner node knows of its measurements, between the measurement callbacks (which
    write it) and the control thread (which reads it): the latest plausible measurement, the
    latest refusal, the stream's arrival intervals, the odometry paired by stamp (``base_from_odom``).
    :meth:`inputs` gives the fields of a ``StepInput``; the core judges them (``supervision.py``).
    Times are ``time.monotonic()``."""

    #: how long the status shows why a measurement was ignored
    ERROR_SHOWN_S = 2.0

    def __init__(self, plausibility: Plausibility, base_from_odom: bool = False):
        self.plausibility = plausibility
        self.base_from_odom = base_from_odom
        self.latest: Measurement | None = None  # the latest plausible measurement
        self._odom_t: float | None = None  # arrival of the latest odometry
        self._odom_yaw: float | None = None
        self._history = OdometryHistory()  # odometry by stamp, paired with joint_states
        self._intervals: deque = deque(maxlen=50)  # arrival intervals of the measurement stream
        self._last_arrival: float | None = None
        self._refused = ("", -math.inf)  # (reason, time) of the latest implausible measurement
        self._error = ("", -math.inf)  # (reason, time) of the latest ignored message
        self.ignored = 0  # messages ignored (malformed or implausible)

    def joints(self, q, q_dot, now: float, stamp: float | None) -> None:
        """A well-formed joint_states: q and q_dot of every coordinate (or, with odometry, of
        the joints after the base), received at ``now``."""
        if self._last_arrival is not None:
            self._intervals.append(now - self._last_arrival)
        self._last_arrival = now
        if not self.base_from_odom:
            self._accept(np.asarray(q), np.asarray(q_dot), now, stamp)
        elif (base := self._history.at(stamp)) is not None:
            self._accept(np.concatenate([base[0], q]), np.concatenate([base[1], q_dot]), now, stamp)

    def odometry(self, pose, rates, now: float, stamp: float | None) -> None:
        """A well-formed odometry (``base_from_odometry``)."""
        pose = np.array(pose, dtype=float)
        if self._odom_yaw is not None:  # odometry's yaw is wrapped to (-pi, pi]; q's theta is not
            pose[2] = self._odom_yaw + math.remainder(pose[2] - self._odom_yaw, math.tau)
        self._odom_yaw, self._odom_t = float(pose[2]), now
        self._history.add(stamp, pose, np.asarray(rates, dtype=float))

    def joint_state_msg(self, msg, names, now: float) -> str:
        """Take a ``sensor_msgs/JointState`` of the coordinates ``names``; '' or why it is ignored."""
        try:
            q, q_dot = measurement_from_joint_state(msg, names)
        except InputError as exc:
            self.ignore(str(exc), now)
            return f"measurement ignored: {exc}"
        self.joints(q, q_dot, now, stamp_of(msg))
        return ""

    def odometry_msg(self, msg, now: float) -> str:
        """Take a ``nav_msgs/Odometry``; '' or why it is ignored."""
        try:
            pose, rates = base_from_odometry(msg)
        except ValueError as exc:
            self.ignore(str(exc), now)
            return f"odom ignored: {exc}"
        self.odometry(pose, rates, now, stamp_of(msg))
        return ""

    def ignore(self, reason: str, now: float) -> None:
        """A message that could not be used (malformed)."""
        self._error = (reason, now)
        self.ignored += 1

    def _accept(self, q, q_dot, now: float, stamp: float | None) -> None:
        m = Measurement(q, q_dot, now, stamp)
        reason = self.plausibility.check(m)
        if reason:
            self._refused = (reason, now)
            self.ignore(reason, now)
            return
        self.latest = m

    def age(self, now: float) -> float:
        """Age of the latest plausible measurement (and, with odometry, of the latest odometry)."""
        m = self.latest
        if m is None:
            return math.inf
        age = now - m.t
        if self.base_from_odom and self._odom_t is not None:
            age = max(age, now - self._odom_t)
        return age

    def inputs(self, now: float) -> dict:
        """The measurement fields of a ``StepInput`` at ``now``."""
        m = self.latest
        reason, when = self._refused
        return {
            "measured": None if m is None else StepMeasured(m.q, m.q_dot, self.age(now), m.stamp),
            "refused": reason,
            "refused_age_s": now - when,
            "stream_period_s": float(np.median(self._intervals)) if len(self._intervals) >= 5 else None,
        }

    def values(self, now: float) -> dict[str, str]:
        """The stream's status values: the latest ignored message (for ``ERROR_SHOWN_S``), the count."""
        reason, when = self._error
        return {
            "measurement_error": reason if now - when < self.ERROR_SHOWN_S else "",
            "measurements_ignored": str(self.ignored),
        }
