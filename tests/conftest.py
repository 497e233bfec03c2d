import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # test helpers (fourbar.py)
sys.path.insert(0, str(HERE.parent / "tools"))  # test and tool support (headless_chromium.py)


@pytest.fixture(scope="session")
def five_bar_layout():
    """The shipped five-bar with its shipped spec (the sweep tests' small closed mechanism)."""
    import pkm_pin as pp
    from pkm_pin.spec.resolve import resolve_spec

    robot = pp.load_robot("five_bar", geometry=False)
    return pp.build_layout(robot, resolve_spec(robot))


#: the five-bar map box of the sweep tests: 8 rows (one per x) of 7 cells at step 0.05
FIVE_BAR_BOUNDS = {"x": (-0.2, 0.2), "y": (0.1, 0.45)}
#: a short UR5 motion on the command line (0.05 s + 0.01 s at rest, the tool's deviation)
UR5_SHORT_MOTION = (
    "dynamics ur5 --from 0,-1,1,0,0,0 --to 0.3,-1,1,0,0,0 --duration 0.05 --settle 0.01 "
    "--frame tool0"
).split()


@pytest.fixture(scope="session")
def five_bar_serial_map(five_bar_layout):
    """The serial reference map of the five-bar over :data:`FIVE_BAR_BOUNDS` (computed once)."""
    from pkm_pin.sweep.run import frequency_map

    return frequency_map(five_bar_layout, step=0.05, bounds=FIVE_BAR_BOUNDS, progress=False)
