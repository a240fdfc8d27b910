"""The env arguments of a training config, without torch or SB3: ``env_kwargs``, what the run builds
its envs from, and ``check_env``, which builds one env as the run builds its training envs, so that
``puma-train --check`` refuses the configs the run refuses (an infeasible trajectory, say), and a
run refuses them before it makes its output folder."""

from __future__ import annotations

from typing import Any

from train.training.config import EnvConfig, TrainConfig, env_trajectory


def env_kwargs(env: EnvConfig) -> dict[str, Any]:
    """``gym.make("PumaTrack-v0", **env_kwargs(cfg))`` arguments; residual mode gets a new controller."""
    kwargs: dict[str, Any] = {
        "trajectory": env_trajectory(env.trajectory),
        "frame_skip": env.frame_skip,
        "friction_scale": env.friction_scale,
        "payload": env.payload,
        "torque_noise_scale": env.torque_noise_scale,
        "observation_noise_scale": env.observation_noise_scale,
        "reward_weights": env.reward_weights,
        "reset_noise_scale": env.reset_noise_scale,
        "max_position_error": env.max_position_error,
        "action_mode": env.action_mode,
        "residual_scale": env.residual_scale,
        "payload_range": env.payload_range,
        "friction_scale_range": env.friction_scale_range,
        "inertia_scale_range": env.inertia_scale_range,
        "observe_previous_action": env.observe_previous_action,
        "observe_error_integral": env.observe_error_integral,
        "error_observation_gain": env.error_observation_gain,
        "sensors": env.sensors,
        "robot_model": env.robot_model,
    }
    if env.action_mode == "residual":
        from controllers import make_controller

        kwargs["residual_controller"] = make_controller(env.residual_controller, model=env.robot_model)
    return kwargs


def check_env(config: TrainConfig) -> tuple[Any, Any]:
    """``ValueError`` (``env: ...``, as the run says it) when ``config``'s envs cannot be built: one
    env, made as the training envs are (``native``: a batch, else ``gym.make``), then closed; and
    (``n_envs: ...``) when ``n_envs`` of them would not fit in the memory available, at the native
    batch's bytes an env (``dummy`` and ``subproc`` envs take more). Returns its observation and
    action spaces (one env's)."""
    import gymnasium as gym

    import puma_env
    from puma_env.vector import PumaTrackVectorEnv, check_fits

    check_fits(config.n_envs, "n_envs")
    try:
        if config.vec_env == "native":
            env: Any = PumaTrackVectorEnv(1, **env_kwargs(config.env))
        else:
            env = gym.make(puma_env.ENV_ID, **env_kwargs(config.env))
    except ValueError as error:
        raise ValueError(f"env: {error}") from None
    native = config.vec_env == "native"
    spaces = (
        (env.single_observation_space, env.single_action_space) if native else (env.observation_space, env.action_space)
    )
    env.close()
    return spaces
