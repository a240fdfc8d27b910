"""A config file that is not valid YAML (or not UTF-8 text): the error names the file, the line and
column, not PyYAML's ``<unicode string>``; the other problems of a config file keep their wording."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
import yaml

from controllers import load_controller_config
from puma_env import trajectories as tr
from puma_env.yaml_files import UniqueKeyLoader, YAMLFileError, read_yaml_file

ROOT = Path(__file__).resolve().parents[1]


def test_a_broken_trajectory_config_names_its_file_and_line(tmp_path: Path):
    path = tmp_path / "broken_circle.yaml"
    path.write_text("type: circle\nradius: 0.1\n\tcenter: [0.6, 0.35]\n", encoding="utf-8")  # a tab indents line 3
    message = (
        f"{path}: not valid YAML (line 3, column 1: while scanning for the next token found character '\\t' that "
        "cannot start any token)"
    )
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        tr.load_trajectory(path)


def test_a_broken_controller_config_names_its_file_and_line(tmp_path: Path):
    path = tmp_path / "broken_osc.yaml"
    path.write_text("type: osc\nkp: [2500, 1500, 400]\nkv: 20: 100\n", encoding="utf-8")
    message = f"{path}: not valid YAML (line 3, column 7: mapping values are not allowed here)"
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        load_controller_config(path)


def test_a_key_given_twice_in_a_controller_config_is_refused(tmp_path: Path):
    path = tmp_path / "twice.yaml"  # PyYAML alone keeps the second kp silently
    path.write_text("type: osc\nkp: [2500, 1500, 400]\nkp: [1, 1, 1]\nkv: [20, 100, 40]\n", encoding="utf-8")
    message = (
        f"{path}: not valid YAML (line 3, column 1: while constructing a mapping found the key 'kp' twice (first on "
        "line 2))"
    )
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        load_controller_config(path)


def raises_exactly(message: str) -> pytest.RaisesContext[ValueError]:
    """``pytest.raises`` of a ValueError whose whole message is ``message``."""
    return pytest.raises(ValueError, match=f"^{re.escape(message)}$")


def test_the_other_file_problems_keep_their_wording(tmp_path: Path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n", encoding="utf-8")
    with raises_exactly(f"{path}: a trajectory config must be a YAML mapping, got list"):
        tr.load_trajectory(path)
    with raises_exactly(f"{path} must be a mapping with a 'type' key, got [1, 2]"):
        load_controller_config(path)
    missing = tmp_path / "missing.yaml"
    with raises_exactly(f"controller config file {str(missing)!r} does not exist"):
        load_controller_config(missing)
    with raises_exactly(f"{missing}: cannot read it (No such file or directory)"):
        tr.load_trajectory(missing)


def test_a_file_that_is_not_utf8_is_a_yaml_file_error_naming_it(tmp_path: Path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: café\n".encode("latin-1"))  # é is one byte, 0xe9, in Latin-1
    message = f"{path}: cannot read it (not UTF-8 text: invalid continuation byte)"
    with pytest.raises(YAMLFileError, match=f"^{re.escape(message)}$"):
        read_yaml_file(path)


def test_numbers_in_exponent_notation_are_numbers_in_every_yaml_file_and_override(tmp_path: Path):
    import yaml

    from puma_env.yaml_files import UniqueKeyLoader
    from train.training.cli import main

    # YAML 1.1 (PyYAML) reads 1e-1 as a string; YAML 1.2, and every other reader, as a number.
    text = "[1e-1, 2E3, -3.5e+2, 1.0e-4, .5, 7, 0x10, 1_000, 12e, e5, 1e5x, .inf]"
    assert yaml.load(text, Loader=UniqueKeyLoader) == [
        0.1,
        2000.0,
        -350.0,
        1e-4,
        0.5,
        7,
        16,
        1000,
        "12e",
        "e5",
        "1e5x",
        float("inf"),
    ]
    path = tmp_path / "circle.yaml"
    path.write_text("type: circle\nradius: 1e-1\nturns: 2e-1\n", encoding="utf-8")
    assert tr.load_trajectory(path).radius == 0.1
    assert main(["sac_smoke", "--check", "--set", "env.trajectory={type: circle, radius: 1e-1}"]) == 0


# Every form of YAML 1.2's core-schema float, [-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?,
# and its .inf and .nan; the whole numbers and the strings that look like numbers stay what they were.
YAML_12_FLOATS = {
    "1e9": 1e9, "1.0e9": 1e9, "6.0e7": 6e7, ".5e3": 500.0, "1.e5": 1e5, "-.5": -0.5, "+.5e-3": 5e-4,
    "1E+9": 1e9, "-2.5E-3": -2.5e-3, "1.": 1.0, "0.5": 0.5, "+12.25": 12.25, "1.0e+9": 1e9, ".inf": math.inf,
    "-.Inf": -math.inf, "+.INF": math.inf,
}  # fmt: skip
NOT_FLOATS = {
    "7": 7, "-7": -7, "0x10": 16, "1_000": 1000, "1.2.3": "1.2.3", "1e": "1e", "1.2e": "1.2e", "e5": "e5",
    ".e5": ".e5", "1e9.5": "1e9.5", "'1e9'": "1e9", "v1.0e9": "v1.0e9", "1.0e9s": "1.0e9s",
}  # fmt: skip


@pytest.mark.parametrize(("text", "value"), [*YAML_12_FLOATS.items(), *NOT_FLOATS.items()])
def test_every_yaml_12_float_is_a_float_and_nothing_else_becomes_one(text, value):
    # Before: 1.0e9, 6.0e7, .5e3, 1.e5, -.5 and +.5e-3 read as strings (YAML 1.1's float wants a
    # signed exponent after a dot, and a digit before the dot after a sign).
    read = yaml.load(f"v: {text}", Loader=UniqueKeyLoader)["v"]
    assert read == value and type(read) is type(value)
    assert math.isnan(yaml.load("[.nan, .NaN, .NAN]", Loader=UniqueKeyLoader)[2])


def test_the_mpc_config_takes_its_weights_in_any_float_form(tmp_path: Path):
    # Before: "position_weight must be a list of 3 finite numbers >= 0 ..., got ['6.0e7', '6.0e7', '6.0e6']".
    text = (ROOT / "configs" / "controllers" / "mpc.yaml").read_text(encoding="utf-8")
    path = tmp_path / "mpc.yaml"
    path.write_text(text.replace("[6.0e+7, 6.0e+7, 6.0e+6]", "[6.0e7, 6.0e7, 6.0e6]"), encoding="utf-8")
    assert "[6.0e7, 6.0e7, 6.0e6]" in path.read_text(encoding="utf-8")
    assert load_controller_config(path) == load_controller_config(ROOT / "configs" / "controllers" / "mpc.yaml")
