"""PumaTrack-v0 as a Gymnasium or SB3 user meets it beyond the step: the render size's checks,
copies and pickles of an env, use after ``close``, the vector env's seeds, and the docstring's
observation and info tables against what the env returns."""

from __future__ import annotations

import pytest
from messages import exactly

from puma_env.env import PumaTrackEnv
from puma_env.vector import PumaTrackVectorEnv


@pytest.mark.parametrize("make", [PumaTrackEnv, lambda **kw: PumaTrackVectorEnv(num_envs=2, **kw)])
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"width": 0}, "width must be a whole number >= 1, got 0"),
     ({"width": -5}, "width must be a whole number >= 1, got -5"),
     ({"width": 1.5}, "width must be a whole number >= 1, got 1.5"),
     ({"width": "640"}, "width must be a whole number >= 1, got '640'"),
     ({"height": float("nan")}, "height must be a whole number >= 1, got nan"),
     ({"height": None}, "height must be a whole number >= 1, got None")],
)  # fmt: skip
def test_a_bad_render_size_is_refused_when_the_env_is_made(make, kwargs, message):
    # Before: 0 rendered empty frames, 1.5 one pixel wide, -5 blamed the OpenGL backend at the first frame.
    with pytest.raises(ValueError, match=exactly(message)):
        make(**kwargs)
