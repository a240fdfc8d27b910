"""The observation scales keep every entry of order one on the lab's tasks (the measurement:
``python -m train.studies.observation_scales``; here on C1 and C4 only, for speed)."""

from __future__ import annotations

from puma_env.observation import OBS_SCALE
from train.evaluation.scenarios import get_scenarios
from train.studies.observation_scales import GROUPS, main, peaks


def test_scaled_entries_peak_at_order_one_under_osc_and_errors_reach_the_clip_untrained():
    """Every scaled (scale != 1) kinematic entry; angles, sines and cosines are radians as they are
    (the tool angle stays near 0 on C1 and C4)."""
    scenarios = get_scenarios(["circle", "nominal"])
    osc, random = peaks(scenarios, "osc"), peaks(scenarios, "random")
    for lo, hi, what in GROUPS:
        if what in ("pose error", "velocity error"):
            assert random[lo:hi].max() == 5.0, what  # an untrained policy leaves the path: the clip
            continue
        if set(OBS_SCALE[lo:hi]) != {1.0}:
            assert 0.1 <= osc[lo:hi].max() <= 10.0, (what, osc[lo:hi])


def test_the_command_prints_the_table(capsys):
    assert main(["--scenarios", "circle"]) == 0
    out = capsys.readouterr().out
    assert "| 6-8 | joint velocity dq | 0.3 |" in out and out.count("\n|") == 2 + len(GROUPS)
