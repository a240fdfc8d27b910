"""Model predictive control of the tool-tip pose x = (x, y, alpha) within the torque limits.

At the current state, with the controller's nominal model frozen there, the computed-torque map

    tau = J^T Lambda (a - J-dot dq) + C(q, dq) dq + G(q) [+ f(dq)] - d_hat  =  B a + c

is linear in the task acceleration a (B = J^T Lambda, which is M J^-1 where J is invertible;
Lambda damped near a singular pose as in ``controllers.osc``; d_hat the momentum observer's
estimate of the torque the model lacks, ``controllers.observer``). Under it the tip moves as a
double integrator, so with a_k held over step k of length h the prediction over H steps is

    x_k = x_0 + k h v_0 + sum_{j<k} h^2 (k - j - 1/2) a_j,    v_k = v_0 + h sum_{j<k} a_j

from the measured pose x_0 and velocity v_0 = J dq. The plan u = (a_0, ..., a_{H-1}) minimizes

    sum_{k=1..H} |x_d(t + k h) - x_k|^2_Wp + |dx_d(t + k h) - v_k|^2_Wv
      + sum_{k=0..H-1} |a_k - ddx_d(t + k h)|^2_Wa + |tau_k - tau_{k-1}|^2_Wr

subject to |B a_k + c| <= (1 - margin) tau_max at every step k (tau_{-1} the torque commanded last;
no rate term on the first call of an episode): a dense QP of 3H variables and 3H constraints, with
the weights of ``MPCConfig``, solved by OSQP or ProxSuite (``controllers.qp``) and warm-started
from the last plan shifted by one step. The torque B a_0 + c is commanded. d_hat enters c, so the
prediction and the torque limits both account for the estimated disturbance: offset-free tracking
of a payload or friction the model lacks, as the observer OSC's.

A solve that fails or reaches its iteration cap never raises: the command is the last solved
plan's next torque (its next acceleration through the current B and c), or, with no plan step
left, the observer OSC's torque; ``fallback`` and ``fallback_count`` say where and how often.
Joint ranges are not constrained: every path here lies inside them and the plan tracks the path,
so a range constraint (nonlinear in a through the inverse kinematics) would never be active.
"""

from __future__ import annotations

import numpy as np

from controllers.config import MPCConfig
from controllers.nominal import NominalModel
from controllers.observer import ObserverOSC
from controllers.qp import QPSolver
from puma_env import kinematics
from puma_env.kinematics import wrap_angle
from puma_env.trajectories.base import Samples
from puma_env.trajectories.tabulated import TabulatedTrajectory


def prediction_matrices(horizon: int, step: float) -> tuple[np.ndarray, np.ndarray]:
    """S_x, S_v (H, H): the double integrator's x_k - x_0 - k h v_0 and v_k - v_0 (k = 1..H) per
    unit acceleration held over step j (column j)."""
    k = np.arange(1, horizon + 1)[:, None]
    j = np.arange(horizon)[None, :]
    before = j < k
    return np.where(before, step * step * (k - j - 0.5), 0.0), np.where(before, step, 0.0)


class MPCController(ObserverOSC):
    """Receding-horizon tracking of task-space paths with the torque limits as hard constraints
    (the module doc, ``help(controllers.mpc)``), over a batch of N envs (one QP per env and step).

    Args:
        config: horizon, weights, solver and the observer OSC's settings (``MPCConfig``).
        nominal: the controller's own model; None builds ``NominalModel()`` (nominal parameters).
    """

    config_type = MPCConfig

    def __init__(self, config: MPCConfig = MPCConfig(), nominal: NominalModel | None = None) -> None:  # noqa: B008 (frozen)
        super().__init__(config, nominal)
        horizon, n = config.horizon, 3 * config.horizon
        sx, sv = prediction_matrices(horizon, config.step)
        wp, wv = np.tile(config.position_weight, horizon), np.tile(config.velocity_weight, horizon)
        self._sx, self._sv = np.kron(sx, np.eye(3)), np.kron(sv, np.eye(3))  # time-major: u[3k + axis]
        self._wp_sx, self._wv_sv = wp[:, None] * self._sx, wv[:, None] * self._sv
        self._wa = np.tile(config.acceleration_weight, horizon)
        self._p_track = self._sx.T @ self._wp_sx + self._sv.T @ self._wv_sv + np.diag(self._wa)
        diff = np.eye(horizon) - np.eye(horizon, k=-1)  # tau_k - tau_{k-1}; row 0 against the last torque
        self._rate_with_last = diff.T @ diff
        self._rate_first_call = diff[1:].T @ diff[1:]
        self._torque_rate_weight = np.array(config.torque_rate_weight)
        self._lead = config.step * np.arange(1, horizon + 1)[:, None]  # k h
        self._offsets = config.step * np.arange(horizon + 1)  # the path's samples at t + k h, k = 0..H
        self._pattern = np.kron(np.eye(horizon), np.ones((3, 3))).astype(bool)
        self._n = n
        self._steps = np.arange(horizon)
        self._solvers: list[QPSolver] = []
        self._resize(0)

    def _resize(self, num_envs: int) -> None:
        n, horizon = self._n, self.config.horizon
        self.plans = np.zeros((num_envs, horizon, 3))  # the last solved plan's accelerations a_k
        self.plan_torques = np.zeros((num_envs, horizon, 3))  # its torques B a_k + c [Nm]
        self._duals = np.zeros((num_envs, n))
        self._plan_step = np.full(num_envs, -1)  # the step of the last plan now commanded; -1: none
        self._last_torque = np.zeros((num_envs, 3))
        self._has_last = np.zeros(num_envs, dtype=bool)
        self._last_time = np.full(num_envs, -np.inf)  # of the last call [s]
        self.fallback_count = np.zeros(num_envs, dtype=np.int64)
        self._fallback = np.zeros(num_envs, dtype=bool)
        self.iterations = np.zeros(num_envs, dtype=np.int64)
        self._solvers = [self._new_solver() for _ in range(num_envs)]

    def _new_solver(self) -> QPSolver:
        c = self.config
        return QPSolver(c.solver, self._n, self._n, c.tolerance, c.max_iterations, self._pattern)  # type: ignore[arg-type]

    @property
    def fallback(self) -> np.ndarray:
        """bool (N,) of the last call (a bool where ``saturated`` is (3,)): where the solve failed or
        hit its iteration cap and the command is the fallback's; False before the first call."""
        if self._single:
            return self._fallback[0] if self._fallback.size else np.False_
        return self._fallback.copy()

    def _reset_state(self, env_ids: np.ndarray) -> None:
        super()._reset_state(env_ids)
        if len(self._plan_step) != self.num_envs:
            self._resize(self.num_envs)
        for env in env_ids.tolist():
            self._solvers[env] = self._new_solver()  # a new episode starts cold
        self._forget(env_ids)
        self.fallback_count[env_ids] = 0
        self._fallback[env_ids] = False

    def _forget(self, env_ids: np.ndarray) -> None:
        """No last plan and no last torque for ``env_ids`` (a new episode)."""
        self._plan_step[env_ids] = -1
        self._has_last[env_ids] = False
        self._last_time[env_ids] = -np.inf

    def problem(
        self, env: int, t: float, x: np.ndarray, v: np.ndarray, b: np.ndarray, c: np.ndarray
    ) -> tuple[np.ndarray, ...]:
        """The QP of env ``env`` at time t [s], pose x and task velocity v (3,), torque map
        tau = B a + c (B (3, 3), c (3,)): (P, g, A, lower, upper) of ``QPSolver.solve``."""
        config, horizon = self.config, self.config.horizon
        p_d, v_d, a_d = self._horizon_samples(env, t)
        error = p_d[1:] - x
        error[:, 2] = wrap_angle(error[:, 2])
        free_error = (error - self._lead * v).reshape(-1)  # the pose error if a = 0 throughout
        g = -(self._wp_sx.T @ free_error + self._wv_sv.T @ (v_d[1:] - v).reshape(-1) + self._wa * a_d[:-1].reshape(-1))
        rate = b.T @ (self._torque_rate_weight[:, None] * b)  # B^T Wr B
        if self._has_last[env]:
            g[:3] += b.T @ (self._torque_rate_weight * (c - self._last_torque[env]))
        steps = self._rate_with_last if self._has_last[env] else self._rate_first_call
        n = 3 * horizon
        p = self._p_track + (steps[:, None, :, None] * rate[None, :, None, :]).reshape(n, n)  # + kron(D^T D, rate)
        a = np.zeros((horizon, 3, horizon, 3))
        a[self._steps, :, self._steps, :] = b  # kron(I_H, B): B a_k per step
        limit = (1.0 - config.torque_margin) * self.torque_limits
        return p, g, a.reshape(n, n), np.tile(-limit - c, horizon), np.tile(limit - c, horizon)

    def _horizon_samples(self, env: int, t: float) -> Samples:
        """The path's (p, dp, ddp) at t + k h, k = 0..H, each (H + 1, 3): rows of its table when it
        is tabulated at those instants (a puma-eval batch), else sampled."""
        tracked = self._batch.tracked[env]  # type: ignore[union-attr]
        if isinstance(tracked, TabulatedTrajectory):
            row = tracked.index.get(t)
            end = None if row is None else row + self.config.horizon
            times = tracked.times
            if end is not None and end < len(times) and abs(times[end] - t - self._offsets[-1]) < 1e-9:
                return tuple(column[row : end + 1] for column in tracked.table)  # type: ignore[return-value]
        return tracked.sample(t + self._offsets)

    def _plan(
        self, env: int, t: float, x: np.ndarray, v: np.ndarray, b: np.ndarray, c: np.ndarray
    ) -> np.ndarray | None:
        """Solve env ``env``'s QP; its first torque, or None when the solve failed."""
        p, g, a, lower, upper = self.problem(env, t, x, v, b, c)
        warm = None
        if self.config.warm_start and self._plan_step[env] >= 0:
            shifted = np.concatenate([self.plans[env, 1:], self.plans[env, -1:]]).reshape(-1)
            warm = (shifted, np.concatenate([self._duals[env, 3:], self._duals[env, -3:]]))
        result = self._solvers[env].solve(p, g, a, lower, upper, warm)
        self.iterations[env] = result.iterations
        if not result.solved:
            return None
        self.plans[env] = result.u.reshape(-1, 3)
        self.plan_torques[env] = self.plans[env] @ b.T + c
        self._duals[env] = result.y
        self._plan_step[env] = 0
        limit = (1.0 - self.config.torque_margin) * self.torque_limits
        return self.plan_torques[env, 0].clip(-limit, limit)  # within the solver's tolerance of it already

    def _law(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, desired: Samples) -> np.ndarray:
        restarted = np.flatnonzero(t < self._last_time)  # a vector env's unreported autoreset, as the observer
        self._forget(restarted)
        self.fallback_count[restarted] = 0  # each episode's own count, as after a reset
        mass, bias = self.nominal.dynamics(q, dq)
        disturbance = self._disturbance(t, q, dq, mass, bias)
        angles = self.nominal.chain_angles(q)
        x, jac, jdot_dq = kinematics.forward_jacobian_and_jdot_dq(angles, dq, self.nominal.link_lengths, check=False)
        b = jac.swapaxes(-1, -2) @ self._task_inertia(jac, mass)  # B = J^T Lambda
        c = bias - (b @ jdot_dq[..., None])[..., 0] - disturbance
        if self.config.friction_compensation:
            c = c + self.nominal.friction(dq, self.config.friction_smoothing)
        v = (jac @ dq[..., None])[..., 0]
        if self._tip is not None:  # a tracker's measurement: the prediction starts at the real tip
            x, v = self._tip
        tau = np.empty_like(q)
        osc: np.ndarray | None = None  # the OSC's torque of the whole batch, once an env needs it
        for env in range(len(t)):
            planned = self._plan(env, float(t[env]), x[env], v[env], b[env], c[env])
            self._fallback[env] = planned is None
            if planned is not None:
                tau[env] = planned
                continue
            self.fallback_count[env] += 1
            step = self._plan_step[env] + 1
            if 0 < step < self.config.horizon:  # the last plan's next acceleration, through today's model
                self._plan_step[env] = step
                tau[env] = b[env] @ self.plans[env, step] + c[env]
            else:
                self._plan_step[env] = -1
                if osc is None:  # on the whole batch: per-env gains and a tracker's tips are rows of it
                    osc = self._osc_torque(q, dq, desired, mass, bias)
                tau[env] = osc[env] - disturbance[env]
        return tau

    def _commanded(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> None:
        super()._commanded(t, q, dq, tau)
        self._last_torque[:] = tau
        self._has_last[:] = True
        self._last_time[:] = t
