"""The URDF arms the tests read: example-robot-data's (a test extra, installed in .venv under
cmeel.prefix) and this repository's own, with the load_urdf arguments that pick each one's chain.

`arm(key)` skips the calling test when example-robot-data is not installed; `ARMS` lists the keys.
"""

from __future__ import annotations

import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "urdf"
EXAMPLE_ROBOTS = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"

# key: (path, load_urdf keyword arguments). The Panda's fingers are prismatic joints below panda_hand,
# off the chain: locked at 0. The UR5's and Kinova's single leaves end in fixed frames (merged).
PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
_ARMS = {
    "panda": (EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf", {"tip": "panda_hand", "lock": PANDA_FINGERS}),
    "ur5": (EXAMPLE_ROBOTS / "ur_description/urdf/ur5_robot.urdf", {"tip": "tool0"}),
    "kinova": (EXAMPLE_ROBOTS / "kinova_description/robots/kinova.urdf", {}),  # Jaco 2, 6 joints, fixed fingers
    "xarm7": (EXAMPLE_ROBOTS / "xarm_description/urdf/xarm7.urdf", {}),
    "mixed4": (DATA / "mixed4.urdf", {"tip": "tcp", "lock": ("flap_joint",)}),  # ours: prismatic, fixed, unaligned
    "planar3": (ROOT / "robots" / "planar3.urdf", {"tip": "tcp"}),
}
ARMS = tuple(_ARMS)


def arm(key: str) -> tuple[Path, dict]:
    """(path, load_urdf keyword arguments) of one arm; skips the test if its file is not installed."""
    path, kwargs = _ARMS[key]
    if not path.is_file():
        pytest.skip(f"{path} is not installed (example-robot-data, the test extra)")
    return path, dict(kwargs)


def example_robot(relative: str) -> Path:
    """A URDF of example-robot-data by its path under robots/; skips the test if it is not installed."""
    path = EXAMPLE_ROBOTS / relative
    if not path.is_file():
        pytest.skip(f"{path} is not installed (example-robot-data, the test extra)")
    return path
