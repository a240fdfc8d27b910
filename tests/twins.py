"""An env that refused a call against its twin that never saw it: the same step counters, random
generators and plant states, then the same next step."""

from __future__ import annotations

from typing import Any

import numpy as np

# Every source of randomness on: reset noise (on by default), observation and torque noise.
NOISY: dict[str, float] = {"observation_noise_scale": 0.01, "torque_noise_scale": 0.02}


def assert_untouched(env: Any, twin: Any) -> None:
    """``env`` (single or vector) is where ``twin`` is: step counters, generators, plant states."""
    core, twin_core = env.unwrapped.core, twin.unwrapped.core
    np.testing.assert_array_equal(core.steps, twin_core.steps)
    assert [r.bit_generator.state for r in core.rngs] == [r.bit_generator.state for r in twin_core.rngs]
    np.testing.assert_array_equal(core.plants.state, twin_core.plants.state)


def assert_same_outputs(out: tuple, twin_out: tuple) -> None:
    """Two ``step`` results, observation to ``info``, bit for bit."""
    for a, b in zip(out[:4], twin_out[:4], strict=True):
        np.testing.assert_array_equal(a, b)
    assert out[4].keys() == twin_out[4].keys()
    for key in out[4]:
        np.testing.assert_array_equal(out[4][key], twin_out[4][key], err_msg=key)
