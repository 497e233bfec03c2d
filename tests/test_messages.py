"""Messages that do not make users guess: a floating robot's static error says how to clamp
it; the frf text gives units, the range and where the largest |H| is."""

import json
import re

import numpy as np
import pytest

import pkm_pin as pp
from pkm_pin.cli import main


def test_a_floating_base_says_how_to_clamp_it(capsys):
    with pytest.raises(pp.MechanismError, match=r"base='fixed'"):
        pp.deflection("talos", "left_sole_link", [0, 0, -10, 0, 0, 0])
    argv = ["static", "talos", "--frame", "left_sole_link", "--wrench", "0 0 -10 0 0 0"]
    assert main(argv) == 2
    assert "--base fixed" in capsys.readouterr().err


def test_frf_text_gives_units_and_the_peak(capsys):
    argv = ["frf", "ur5", "--frame", "tool0", "--input", "Fz", "--output", "uz"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "(m/N)" in out and "None" not in out
    peak = re.search(r"largest \|receptance\| ([0-9.e+-]+) m/N at ([0-9.e+-]+) Hz", out)
    assert peak, out
    assert (
        main(["frf", "ur5", "--frame", "tool0", "--input", "Fz", "--output", "uz", "--json"]) == 0
    )
    d = json.loads(capsys.readouterr().out)
    f = np.asarray(d["frequencies_hz"])
    step = np.log(f[1] / f[0])  # the log grid's relative step (1.8 %)
    # the peak of a lightly damped receptance (zeta 0.02) is at a natural frequency, to the
    # grid's step (the damped peak moves by zeta^2 = 4e-4 only)
    fn = np.asarray(d["natural_frequencies_hz"])
    assert np.min(np.abs(np.log(float(peak.group(2)) / fn))) <= step


def test_an_optimum_is_one_verdict():
    """The verdict follows feasibility and the KKT residual, not the optimiser's message."""
    from pkm_pin.design.verdict import KKT_TOL, design_verdict

    assert design_verdict(True, 0.0, KKT_TOL) == (
        True,
        f"optimum: feasible, KKT residual 0.00e+00 <= {KKT_TOL:g} (scaled)",
    )
    ok, text = design_verdict(True, 10 * KKT_TOL, KKT_TOL)
    assert not ok and text.startswith("not an optimum")
    ok, text = design_verdict(False, 0.0, KKT_TOL)
    assert not ok and text.startswith("infeasible")
