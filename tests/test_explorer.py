"""The workspace explorer (``pkm-pin map ... --html``, pkm_pin.output.explorer): the map's
cells as the map has them, and a clicked cell's first modes animated, in a real browser."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import FIVE_BAR_BOUNDS

import pkm_pin as pp
from pkm_pin.output.explorer import explorer_data, save_explorer
from pkm_pin.output.mode_plots import skeleton_segments
from pkm_pin.sweep.run import frequency_map

CHROMIUM = "/usr/bin/chromium"


@pytest.fixture(scope="module")
def five_bar_map(five_bar_layout):
    fmap = frequency_map(five_bar_layout, step=0.05, bounds=FIVE_BAR_BOUNDS, progress=False)
    return five_bar_layout, fmap


def test_the_cells_modes_are_the_maps(five_bar_map):
    layout, fmap = five_bar_map
    d = explorer_data(layout, fmap, max_cells=10)
    regular = np.flatnonzero(fmap.reachable & ~fmap.singular)
    assert 0 < len(d["cells"]) <= 10
    assert f"of {regular.size} regular reachable cells" in d["note"]
    n_segments = len(skeleton_segments(pp.build_model(layout))[0])
    for c, cell in d["cells"].items():
        # the IKP found the map's branch: the same f1 (the same model at the same pose)
        assert cell["modes"][0]["f"] == pytest.approx(fmap.f1[c], rel=1e-6, abs=0)
        assert len(cell["rest"]) == n_segments == len(cell["modes"][0]["move"])
    assert d["f1"] == [None if not np.isfinite(v) else float(v) for v in fmap.f1]
    assert d["omega1"] == fmap.omega1


@pytest.mark.skipif(not Path(CHROMIUM).is_file(), reason=f"needs Chromium at {CHROMIUM}")
def test_clicking_a_cell_animates_its_modes(five_bar_map, tmp_path):
    from headless_chromium import HeadlessPage

    layout, fmap = five_bar_map
    path = save_explorer(layout, fmap, tmp_path / "explorer.html", max_cells=8)
    data = json.loads(path.read_text().split('id="explorer-data">')[1].split("</script>")[0])
    with HeadlessPage(
        path, size=(900, 600), chromium=CHROMIUM, timeout=60, ready="window.explorer_ready === true"
    ) as b:
        legend = b.eval("document.getElementById('legend').innerText")
        assert f"Omega_1 = {fmap.omega1:.3f} Hz" in legend and "grey: unreachable" in legend
        assert b.eval("document.querySelectorAll('rect.cell').length") == fmap.f1.size
        assert b.eval("document.querySelectorAll('rect.picked').length") == len(data["cells"])
        c = int(b.eval("document.querySelector('rect.picked').getAttribute('data-cell')"))
        b.eval("document.querySelector('rect.picked').dispatchEvent(new Event('click')); true")
        b.wait_for("window.explorer_shown !== undefined")
        title = b.eval("document.getElementById('cell-title').innerText")
        assert f"f1 = {fmap.f1[c]:.3f} Hz" in title
        buttons = b.eval(
            "Array.from(document.querySelectorAll('#cell-modes button')).map(x => x.textContent)"
        )
        assert buttons[0].startswith("mode 1 - ") and buttons[0].endswith(" Hz")
        shown = float(buttons[0].split(" - ")[1].split()[0])  # 4 significant digits
        assert shown == pytest.approx(data["cells"][str(c)]["modes"][0]["f"], rel=5e-4, abs=0)
        b.wait_for("document.getElementById('bones').getAttribute('d') !== null")
        shapes = []
        for _ in range(3):  # the skeleton moves: the drawn path changes with the time
            shapes.append(b.eval("document.getElementById('bones').getAttribute('d')"))
            time.sleep(0.3)
        assert shapes[0].count("M") == len(data["cells"][str(c)]["rest"])
        assert len(set(shapes)) > 1
