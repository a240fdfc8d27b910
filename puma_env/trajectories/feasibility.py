"""Can the arm follow a trajectory? Reach, singularity, joint ranges and torques along it.

Sampled every ``dt`` from 0 to the duration (both included). Per sample:

* reach margin [m]: with the orientation alpha fixed, the wrist centre x - L3 (sin alpha,
  cos alpha) must lie at a distance r from the shoulder in [|L1 - L2|, L1 + L2]; the margin is
  min(L1 + L2 - r, r - |L1 - L2|), negative out of reach (``kinematics.wrist_distance`` and
  ``reach_margin``, the reach test of ``kinematics.inverse``; such samples skip IK and count as
  infeasible);
* sigma [m/rad]: the smallest singular value of the translational Jacobian at the IK solution
  (``kinematics.min_singular_value``), infeasible below ``sigma_threshold`` (task trajectories
  only: a joint trajectory never inverts J). With alpha fixed, the full 3x3 Jacobian is singular
  exactly on the reach's edge (the wrist stretched or folded), so the reach margin measures that
  singularity; sigma only vanishes when the whole arm, tool included, is collinear;
* joint margins [rad]: distance of each q_i to the model's joint range, negative outside;
* torques [Nm]: inverse dynamics (``mujoco.mj_inverse``, so gravity, inertia, Coriolis and the
  model's viscous and Coulomb friction; joint-limit forces left out) at q from IK,
  dq = J^-1 dx, ddq = J^-1 (ddx - Jdot dq), against the actuators' limits.

For a joint trajectory q, dq, ddq come from the trajectory itself (no IK); its reach margin is that
of its forward kinematics (never negative; zero where the arm is stretched or folded).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from puma_env import kinematics
from puma_env.kinematics import ELBOWS, NEAR_SINGULAR_SIGMA, Elbow
from puma_env.model import LinkLengths, joint_offsets, joint_ranges, link_lengths, load_model, torque_limits
from puma_env.trajectories.base import (
    Space,
    Trajectory,
    as_finite,
    as_positive,
    check_duration,
    check_finite_samples,
    check_trajectory_protocol,
)
from puma_env.validation import check_choice

_DET_TOL = 1e-12  # |det J| below this: J^-1 undefined, torques unknown
# The most sample intervals ``check_feasible`` takes: MAX_DURATION every 1 ms, as the env tabulates
# at most (a dt of 1e-12 s asked for terabytes).
MAX_SAMPLES = 3.6e6


@dataclass(frozen=True)
class Extreme:
    """The worst value of a quantity along the trajectory, when it occurs and for which joint.

    Attributes:
        value: the worst value, in the quantity's unit (NaN when no sample has one).
        time: when it occurs [s].
        joint: 0-based joint index (0 is q1) where the quantity is per joint, else None.
    """

    value: float
    time: float
    joint: int | None = None


_NONE = Extreme(math.nan, math.nan)


@dataclass(frozen=True, eq=False)
class FeasibilityReport:
    """Result of ``check_feasible``; ``problems`` holds one message per violated criterion.

    Attributes:
        ok: no problem found.
        problems: one message per violated criterion: when, the worst sample and by how much.
        space: the trajectory's space, "joint" or "task".
        min_reach_margin: the smallest ``reach_margin`` [m].
        min_sigma: the smallest ``sigma`` [m/rad].
        min_joint_margin: the smallest ``joint_margin`` [rad], with its joint.
        max_torque_ratio: the largest |tau_i| / limit_i, with its joint.
        max_abs_torque: |tau| [Nm] at the joint and time of ``max_torque_ratio``.
        times: (n,) the sample times [s].
        reach_margin: (n,) [m] how far the wrist centre's distance from the shoulder lies inside the
            arm's reach [abs(L1 - L2), L1 + L2]; negative out of reach.
        sigma: (n,) [m/rad] the smallest singular value of the translational Jacobian, NaN out of reach.
        joint_margin: (n, 3) [rad] each joint's distance to the nearer end of its range (negative
            outside), NaN out of reach.
        torque: (n, 3) [Nm] the inverse dynamics' joint torques, NaN out of reach or singular.
        torque_limits: (3,) [Nm] the model's limits.
        sigma_threshold: [m/rad] below it a task trajectory counts as near a singularity.
    """

    ok: bool
    problems: tuple[str, ...]
    space: Space
    min_reach_margin: Extreme
    min_sigma: Extreme
    min_joint_margin: Extreme
    max_torque_ratio: Extreme
    max_abs_torque: Extreme
    times: np.ndarray
    reach_margin: np.ndarray
    sigma: np.ndarray
    joint_margin: np.ndarray
    torque: np.ndarray
    torque_limits: np.ndarray
    sigma_threshold: float

    def raise_if_infeasible(self) -> None:
        """Raise ``ValueError`` listing every problem when not ``ok``: when it holds (the stretches of
        samples), its worst sample and by how much."""
        if not self.ok:
            raise ValueError("infeasible trajectory: " + "; ".join(self.problems))

    def summary(self) -> str:
        """One line: the worst values and where they occur."""
        r, s, j, tq = self.min_reach_margin, self.min_sigma, self.min_joint_margin, self.max_torque_ratio
        return (
            f"{'ok' if self.ok else 'INFEASIBLE'}: reach margin {r.value * 1e3:.1f} mm (t={r.time:.2f} s), "
            f"sigma_min {s.value:.4f} m/rad (t={s.time:.2f} s), joint margin {j.value:.3f} rad "
            f"(t={j.time:.2f} s), torque {tq.value * 100:.1f} % of the limit (t={tq.time:.2f} s)"
        )


def sample_times(duration: float, dt: float) -> np.ndarray:
    """0, dt, 2 dt, ... and the duration itself."""
    n = math.floor(duration / dt + 1e-9) + 1
    times = np.arange(n) * dt
    if times[-1] < duration - 1e-9:
        times = np.append(times, duration)
    return np.minimum(times, duration)


def _joint_motion(
    trajectory: Trajectory, times: np.ndarray, elbow: Elbow, lengths: LinkLengths, offsets: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(wrist distance, reachable mask, q, dq, ddq) with NaN rows where unreachable or singular; q
    are the chain's angles (the plant's q + ``offsets``)."""
    p, dp, ddp = (np.asarray(s, dtype=np.float64) for s in trajectory.sample(times))
    check_finite_samples((p, dp, ddp), times)
    n = times.shape[0]
    if trajectory.space == "joint":
        p = p + offsets
        return kinematics.wrist_distance(kinematics.forward(p, lengths), lengths), np.ones(n, bool), p, dp, ddp
    distance = kinematics.wrist_distance(p, lengths)
    reachable = kinematics.reach_margin(distance, lengths) >= -kinematics.REACH_TOLERANCE
    q, dq, ddq = np.full((n, 3), np.nan), np.full((n, 3), np.nan), np.full((n, 3), np.nan)
    if np.any(reachable):
        q[reachable] = kinematics.inverse(p[reachable], elbow, lengths)
    jac = kinematics.jacobian(np.where(reachable[:, None], q, 0.0), lengths)
    regular = reachable & (np.abs(np.linalg.det(jac)) > _DET_TOL)
    if np.any(regular):
        j = jac[regular]
        dq[regular] = np.linalg.solve(j, dp[regular][:, :, None])[:, :, 0]
        jd = kinematics.jacobian_dot(q[regular], dq[regular], lengths)
        rhs = ddp[regular] - np.einsum("nij,nj->ni", jd, dq[regular])
        ddq[regular] = np.linalg.solve(j, rhs[:, :, None])[:, :, 0]
    return distance, reachable, q, dq, ddq


def _torques(model: mujoco.MjModel, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    # A copy without joint-limit constraints: outside its range a joint's limit force would count as
    # torque the motors must supply (joint ranges are checked on their own); friction stays in.
    model = copy.copy(model)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
    data = mujoco.MjData(model)
    out = np.full(q.shape, np.nan)
    for k in np.flatnonzero(np.all(np.isfinite(ddq), axis=1)):
        data.qpos[:], data.qvel[:], data.qacc[:] = q[k], dq[k], ddq[k]
        mujoco.mj_inverse(model, data)
        out[k] = data.qfrc_inverse
    return out


def _argmin_flat(values: np.ndarray) -> int:
    """The flat index of the smallest finite entry of an array with one."""
    return int(np.argmin(np.where(np.isfinite(values), values, np.inf)))


def _argmin(values: np.ndarray, times: np.ndarray) -> Extreme:
    """The smallest finite entry of a (n,) or (n, 3) array with its time (and joint)."""
    if not np.any(np.isfinite(values)):
        return _NONE
    k = _argmin_flat(values)
    if values.ndim == 1:
        return Extreme(float(values[k]), float(times[k]))
    row, col = divmod(k, values.shape[1])
    return Extreme(float(values[row, col]), float(times[row]), col)


def _when(mask: np.ndarray, times: np.ndarray, dt: float) -> str:
    """Where a (n,) mask holds: ``t=A to B s and t=C s (k of n samples, every dt s)``, its runs of
    consecutive samples (the first three, then how many more)."""
    flagged = np.flatnonzero(mask)
    starts = flagged[np.r_[True, np.diff(flagged) > 1]]
    ends = flagged[np.r_[np.diff(flagged) > 1, True]]
    runs = [
        f"t={times[a]:.2f} s" if a == b else f"t={times[a]:.2f} to {times[b]:.2f} s"
        for a, b in zip(starts[:3], ends[:3], strict=True)
    ]
    if starts.size > 3:
        more = starts.size - 3
        runs.append(f"{more} more stretch{'es' if more > 1 else ''}")
    listed = runs[0] if len(runs) == 1 else ", ".join(runs[:-1]) + " and " + runs[-1]
    return f"{listed} ({flagged.size} of {times.size} samples, every {dt:g} s)"


def joint_range_problem(q: np.ndarray, ranges: np.ndarray, times: np.ndarray, dt: float) -> str | None:
    """Where the joint path ``q`` (n, 3) [rad], sampled at ``times`` [s] every ``dt``, leaves the
    joints' ``ranges`` (3, 2) [rad]: the joint farthest out, when it is out (every stretch) and its
    worst sample; None when every joint stays within its range (its ends included)."""
    joint_margin = np.minimum(q - ranges[:, 0], ranges[:, 1] - q)
    worst = _argmin(joint_margin, times)
    if worst.joint is None or worst.value >= 0.0:
        return None
    j = worst.joint
    lo, hi = ranges[j]
    worst_q = q[_argmin_flat(joint_margin[:, j]), j]
    return (
        f"joint {j + 1} leaves its range [{lo:.4f}, {hi:.4f}] rad at {_when(joint_margin[:, j] < 0, times, dt)}, "
        f"the worst at t={worst.time:.2f} s: q{j + 1} = {worst_q:.4f} rad, {-worst.value:.4f} rad "
        f"{'below' if worst_q < lo else 'above'} the range"
    )


def check_feasible(
    trajectory: Trajectory,
    model: mujoco.MjModel | None = None,
    dt: float = 0.01,
    elbow: Elbow = "down",
    sigma_threshold: float = NEAR_SINGULAR_SIGMA,
) -> FeasibilityReport:
    """Sample ``trajectory`` every ``dt`` [s] and check it on ``model`` (default
    ``puma_env.model.load_model()``), IK on the ``elbow`` branch (the lab's is "down")."""
    check_trajectory_protocol(trajectory, ("joint", "task"), "check_feasible")  # as the env and controllers do
    duration = check_duration(trajectory, strict=False)  # before sampling it: 1e9 turns asked for 3.6 TiB
    if model is not None and not isinstance(model, mujoco.MjModel):
        raise ValueError(f"model must be a mujoco.MjModel or None, got {model!r}")
    dt = as_positive(dt, "dt", "s")
    if duration / dt > MAX_SAMPLES:  # the samples' arrays would be allocated at once
        raise ValueError(
            f"dt must be a finite number >= {duration / MAX_SAMPLES:g} [s] for a duration of {duration:g} s, at most "
            f"{MAX_SAMPLES / 1e6:g} million samples (an hour every 1 ms), got {dt!r}"
        )
    sigma_threshold = as_finite(sigma_threshold, "sigma_threshold", "m/rad")
    check_choice("elbow", elbow, ELBOWS)
    model = load_model() if model is None else model
    lengths = link_lengths(model)
    ranges, limits = joint_ranges(model), torque_limits(model)
    times = sample_times(duration, dt)
    # The chain's angles are the plant's q + offsets (the forearm offset: 0 unless pumasim).
    offsets = joint_offsets(model)
    distance, reachable, chain_q, dq, ddq = _joint_motion(trajectory, times, elbow, lengths, offsets)
    margin = kinematics.reach_margin(distance, lengths)
    q = chain_q - offsets
    sigma = np.full(times.shape, np.nan)
    sigma[reachable] = kinematics.min_singular_value(chain_q[reachable], lengths)
    joint_margin = np.minimum(q - ranges[:, 0], ranges[:, 1] - q)
    torque = _torques(model, q, dq, ddq)
    ratio = np.abs(torque) / limits

    reach_ext, sigma_ext = _argmin(margin, times), _argmin(sigma, times)
    joint_ext = _argmin(joint_margin, times)
    if np.any(np.isfinite(ratio)):
        row, col = divmod(int(np.argmax(np.where(np.isfinite(ratio), ratio, -np.inf))), 3)
        ratio_ext = Extreme(float(ratio[row, col]), float(times[row]), col)
        torque_ext = Extreme(float(abs(torque[row, col])), float(times[row]), col)
    else:
        ratio_ext = torque_ext = _NONE

    # Each problem: when it holds (every stretch of samples), then its worst sample and by how much.
    problems: list[str] = []
    if not np.all(reachable):
        l1, l2, _ = lengths
        inner, outer = abs(l1 - l2), l1 + l2
        worst_r = float(distance[_argmin_flat(margin)])
        problems.append(
            f"out of reach at {_when(~reachable, times, dt)}, the worst at t={reach_ext.time:.2f} s: the wrist "
            f"centre {worst_r:.4f} m from the shoulder, {-reach_ext.value * 1e3:.1f} mm "
            f"{'farther' if worst_r > outer else 'closer'} than the arm's reach of {inner:.4f} to {outer:.4f} m"
        )
    # A joint trajectory never inverts J, so only a task trajectory fails near a singularity (the
    # lab's B1 passes through the stretched arm, q2 = pi/2, at its via point).
    if trajectory.space == "task" and sigma_ext.value < sigma_threshold:
        problems.append(
            f"near a singularity at {_when(sigma < sigma_threshold, times, dt)}, the worst at "
            f"t={sigma_ext.time:.2f} s: the smallest singular value of J is {sigma_ext.value:.4g} m/rad, "
            f"below the threshold {sigma_threshold:g} m/rad"
        )
    if (problem := joint_range_problem(q, ranges, times, dt)) is not None:
        problems.append(problem)
    moving = np.all(np.isfinite(ddq), axis=1)  # J inverted: the joint motion is known
    singular = reachable & ~moving
    if np.any(singular):
        problems.append(
            f"singular at {_when(singular, times, dt)}: J cannot be inverted there, the joint velocities are unbounded"
        )
    overflow = moving & ~np.all(np.isfinite(torque), axis=1)
    if np.any(overflow):
        problems.append(
            f"torque is not finite at {_when(overflow, times, dt)}: the model's inverse dynamics overflow "
            "(a mass or inertia too large for float64)"
        )
    if ratio_ext.joint is not None and ratio_ext.value > 1.0:
        j = ratio_ext.joint
        problems.append(
            f"torque of joint {j + 1} exceeds its limit of {limits[j]:.1f} Nm at "
            f"{_when(ratio[:, j] > 1.0, times, dt)}, the worst at t={ratio_ext.time:.2f} s: {torque_ext.value:.1f} Nm"
        )
    for arr in (times, margin, sigma, joint_margin, torque, limits):
        arr.setflags(write=False)
    return FeasibilityReport(
        ok=not problems,
        problems=tuple(problems),
        space=trajectory.space,
        min_reach_margin=reach_ext,
        min_sigma=sigma_ext,
        min_joint_margin=joint_ext,
        max_torque_ratio=ratio_ext,
        max_abs_torque=torque_ext,
        times=times,
        reach_margin=margin,
        sigma=sigma,
        joint_margin=joint_margin,
        torque=torque,
        torque_limits=limits,
        sigma_threshold=sigma_threshold,
    )
