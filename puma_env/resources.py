"""Files shipped inside the package: the YAML configs and the learned policies (SAC, PPO).

The readable sources are the repository's ``configs/`` and ``policies/`` folders. In the package
they are ``puma_env/data/configs`` and ``puma_env/data/policies``: symbolic links to those folders in
a checkout (so there is one copy of each file, and an editable install reads it), real folders in
an installed wheel (the build copies the files). Both are found here through
``importlib.resources``, so the code never assumes where the package was installed.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def data_dir() -> Path:
    """``puma_env/data``, as a file-system path."""
    root = files("puma_env") / "data"
    if not isinstance(root, Path):  # e.g. puma_env imported from a zip archive
        raise RuntimeError(f"puma_env's data files need an unpacked install, found {root!r}")
    return root


def configs_dir() -> Path:
    """The shipped ``configs/`` folder (controllers/, trajectories/, training and RL Zoo configs)."""
    return (data_dir() / "configs").resolve()


def policies_dir() -> Path:
    """The shipped ``policies/`` folder: ``<name>/model.zip`` with its ``config.yaml``."""
    return (data_dir() / "policies").resolve()
