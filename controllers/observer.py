"""OSC with a generalized-momentum disturbance observer (De Luca & Mattone, ICRA 2005).

The plant is M(q) ddq + C(q, dq) dq + G(q) [+ f(dq)] = tau + tau_d, with tau_d every torque the
controller's nominal model lacks (a payload, friction beyond the nominal, torque noise). The
generalized momentum p = M(q) dq obeys

    dp/dt = tau + tau_d + C(q, dq)^T dq - G(q) [- f(dq)]

(dM/dt = C + C^T), so tau_d follows from p, the commanded torque and the model alone: no joint
acceleration, only q and dq measured. The continuous observer r = K_O (p - int (tau + C^T dq - G
[- f] + r) dt) makes the estimate r a first-order low-pass of tau_d with bandwidth K_O [1/s].

At 100 Hz with the torque held between control steps, the observer here is that law over one
step: the momentum balance of the last step gives the mean disturbance over it,

    y_k = (p_k - p_{k-1}) / dt - tau_{k-1} - (beta_k + beta_{k-1}) / 2,   beta = C^T dq - G [- f]

(trapezoidal in beta, exact in the held torque), and the estimate follows y with a first-order
(``order = 1``: r_k = r_{k-1} + g (y_k - r_{k-1}), g = 1 - exp(-K_O dt), the exact sampled
low-pass) or a second-order filter (``order = 2``: the estimate and its rate, a double pole at
exp(-K_O dt), the sampled -K_O, no lag on a ramp; the gains 1 - z^2 and (1 - z)^2 / dt,
z = exp(-K_O dt), place it there at any K_O). y_k is the mean over the last step while the
torque is held over the next one: ``lookahead`` [s] extrapolates the estimate by its rate (second
order only; one step, 0.01 s, spans the two).

The control law is the OSC's with the estimate cancelled, tau = tau_osc - r. The observer's model
is the controller's own: with ``friction_compensation`` the nominal friction f is in both, so the
estimate is only the friction the model lacks and nothing is cancelled twice.
"""

from __future__ import annotations

import numpy as np

from controllers.config import OSCObserverConfig, check_observer
from controllers.nominal import NominalModel
from controllers.osc import OperationalSpaceController
from puma_env.trajectories.base import Samples
from puma_env.validation import check_whole


class MomentumObserver:
    """The sampled momentum observer of the module doc (``help(controllers.observer)``) over a batch
    of N envs.

    Args:
        gain: bandwidth K_O [1/s] (> 0).
        order: 1 (first-order estimate) or 2 (estimate and rate, double pole at -K_O).
        lookahead: how far ahead the second-order estimate is extrapolated [s] (>= 0).
    """

    def __init__(self, num_envs: int, gain: float, order: int = 1, lookahead: float = 0.0) -> None:
        num_envs = check_whole("num_envs", num_envs, minimum=0)
        self.gain, self.order, self.lookahead = check_observer(gain, order, lookahead)
        self.estimate = np.zeros((num_envs, 3))  # r [Nm]: the disturbance torque estimate
        self.rate = np.zeros((num_envs, 3))  # dr/dt [Nm/s] (second order)
        self._time = np.full(num_envs, np.nan)  # of the last sample; nan: no sample yet
        self._momentum = np.zeros((num_envs, 3))
        self._beta = np.zeros((num_envs, 3))
        self._torque = np.zeros((num_envs, 3))

    def reset(self, env_ids: np.ndarray) -> None:
        """Forget ``env_ids``' estimate and last sample (a new episode)."""
        for state in (self.estimate, self.rate, self._momentum, self._beta, self._torque):
            state[env_ids] = 0.0
        self._time[env_ids] = np.nan

    def update(self, t: np.ndarray, momentum: np.ndarray, beta: np.ndarray) -> np.ndarray:
        """Take the sample at times t (N,): momentum p = M dq and beta = C^T dq - G [- f] (N, 3).
        Returns the torque to cancel over the next step [Nm], (N, 3). A time earlier than an env's
        last sample (a vector env's autoreset) restarts that env's estimate; the same time again
        replaces the last sample without a step."""
        dt = t - self._time
        restarted = dt < 0  # an autoreset nobody reported: that env's episode starts afresh
        if np.any(restarted):
            self.reset(np.flatnonzero(restarted))
            dt = np.where(restarted, np.nan, dt)
        step = dt > 0  # nan (first sample) compares False: no update
        if np.any(step):
            h = dt[step][:, None]
            mean = (
                (momentum[step] - self._momentum[step]) / h - self._torque[step] - 0.5 * (beta[step] + self._beta[step])
            )
            estimate, rate = self.estimate[step], self.rate[step]
            if self.order == 1:
                estimate = estimate + (1.0 - np.exp(-self.gain * h)) * (mean - estimate)
            else:  # a double pole at z = exp(-K_O h) on (estimate, rate), placed exactly
                # (forward Euler's gains 2 K_O h and K_O^2 h leave the unit circle above K_O h = 0.83)
                z = np.exp(-self.gain * h)
                predicted = estimate + rate * h
                innovation = mean - predicted
                estimate = predicted + (1.0 - z**2) * innovation
                rate = rate + (1.0 - z) ** 2 / h * innovation
            self.estimate[step], self.rate[step] = estimate, rate
        self._time = np.where(np.isnan(self._time) | step, t, self._time)
        self._momentum[:] = momentum
        self._beta[:] = beta
        return self.estimate + self.lookahead * self.rate if self.order == 2 else self.estimate.copy()

    def record(self, torque: np.ndarray) -> None:
        """The torques commanded for the step after the last sample [Nm], (N, 3)."""
        self._torque[:] = torque


class ObserverOSC(OperationalSpaceController):
    """OSC that estimates the torque its nominal model lacks and cancels it (the module doc,
    ``help(controllers.observer)``, has the law).

    Args:
        config: the OSC's gains and options plus the observer's (``OSCObserverConfig``).
        nominal: the controller's own model; None builds ``NominalModel()`` (nominal parameters).
    """

    config_type = OSCObserverConfig

    def __init__(self, config: OSCObserverConfig = OSCObserverConfig(), nominal: NominalModel | None = None) -> None:  # noqa: B008 (frozen)
        super().__init__(config, nominal)
        self.observer = MomentumObserver(0, config.observer_gain, config.observer_order, config.observer_lookahead)

    @property
    def disturbance_estimate(self) -> np.ndarray:
        """The observer's estimate of the unmodelled joint torque [Nm], (N, 3) (or (3,) where
        ``saturated`` is)."""
        return self.observer.estimate[0].copy() if self._single else self.observer.estimate.copy()

    def _reset_state(self, env_ids: np.ndarray) -> None:
        if len(self.observer.estimate) != self.num_envs:
            config = self.config
            self.observer = MomentumObserver(
                self.num_envs, config.observer_gain, config.observer_order, config.observer_lookahead
            )
        self.observer.reset(env_ids)

    def _disturbance(
        self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, mass: np.ndarray, bias: np.ndarray
    ) -> np.ndarray:
        """The observer's sample at (t, q, dq): the torque to cancel over the next step [Nm], (N, 3)."""
        # beta = C^T dq - G [- f] = dM/dt dq - (C dq + G) [- f]: the model's side of dp/dt.
        beta = (self.nominal.mass_matrix_rate(q, dq) @ dq[..., None])[..., 0] - bias
        if self.config.friction_compensation:
            beta = beta - self.nominal.friction(dq, self.config.friction_smoothing)
        return self.observer.update(t, (mass @ dq[..., None])[..., 0], beta)

    def _law(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, desired: Samples) -> np.ndarray:
        mass, bias = self.nominal.dynamics(q, dq)
        disturbance = self._disturbance(t, q, dq, mass, bias)
        return self._osc_torque(q, dq, desired, mass, bias) - disturbance

    def _commanded(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> None:
        self.observer.record(tau)
