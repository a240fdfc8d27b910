"""puma-env: a planar PUMA 560 in MuJoCo, the lab's kinematics, trajectories and tracking env.

Importing the package registers ``PumaTrack-v0`` with Gymnasium.
"""

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

ENV_ID = "PumaTrack-v0"

if ENV_ID not in registry:
    # The episode length comes from the trajectory (truncation inside the env), so no TimeLimit.
    register(
        id=ENV_ID, entry_point="puma_env.env:PumaTrackEnv", vector_entry_point="puma_env.vector:PumaTrackVectorEnv"
    )

__all__ = ["ENV_ID", "__version__"]
