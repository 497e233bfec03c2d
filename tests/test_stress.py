"""Section forces and stresses (pkm_pin.analysis.stress) against beam theory and equilibrium.

References, none taken from the code:

* a cantilever (L = 1 m along x, tests/data/cantilever.urdf) under a tip wrench: the section
  at ``x`` carries the tip wrench carried back to it, ``N = Fx``, ``V = F``, ``T = Cx``,
  ``M(x) = C + (L - x) e_x x F``; under its weight ``w = rho A g`` per metre:
  ``V(x) = w (L - x)``, ``M(x) = w (L - x)^2 / 2``; von Mises of a circle at the clamp
  ``sqrt((|N|/A + M c / I)^2 + 3 (T c / J)^2)`` (exact: the cubic elements are exact for end
  loads and for the consistent loads of a uniform field);
* every cut of a serial arm (the UR5) carries exactly the tool wrench carried to the cut;
* the platform of the 3T1R PKM is in equilibrium under its legs' end forces and the wrench.

Tolerances: :func:`tolerances.force_roundoff` (the solve's residual and the element products,
``FACTOR eps sum |K_e| |x_e|``, times the lever for moments).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import UR5_SHORT_MOTION
from tolerances import force_roundoff, span

import pkm_pin as pp
from pkm_pin.analysis.linearity import SmallDisplacementWarning
from pkm_pin.analysis.statics import static_deflection
from pkm_pin.errors import SpecError
from pkm_pin.spec.elastic import ElasticSpec, LinkSpec
from pkm_pin.spec.materials import MATERIALS, Material, material_from_dict
from pkm_pin.spec.sections import Circle, Rectangle, RectTube, Tube

DATA = Path(__file__).parent / "data"
STEEL = Material.from_nu(2.1e11, 0.3, 7850.0, yield_strength=3.55e8)
D = 0.02
ROD = Circle(D)


def cantilever(elements=8, section=ROD, name="cantilever", condensation="none"):
    spec = ElasticSpec(
        defaults=LinkSpec(
            material=STEEL, section=section, elements=elements, mass="material", tip=None
        ),
        links={"beam": {"tip": "tip_frame"}},
    )
    robot = pp.load_robot(DATA / f"{name}.urdf", geometry=False)
    return pp.build_model(pp.build_layout(robot, spec), condensation=condensation)


def quiet_deflection(model, loads=(), gravity=False):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SmallDisplacementWarning)
        return static_deflection(model, loads, gravity=gravity)


def carried(wrench, point, at):
    """The wrench [F; C] at ``point`` carried to ``at``: [F; C + (point - at) x F]."""
    w = np.asarray(wrench, float)
    return np.r_[w[:3], w[3:] + np.cross(np.asarray(point) - at, w[:3])]


@pytest.mark.parametrize("condensation", ["none", "cammarata"])
def test_cantilever_tip_wrench_closed_form(condensation):
    m = cantilever(condensation=condensation)
    w = np.array([300.0, -40.0, 25.0, 6.0, -3.0, 2.0])
    d = quiet_deflection(m, [("tip_frame", w)])
    sf = d.section_forces()
    tol = force_roundoff(m, d.x) * (1 + span(m))
    x = sf.points[:, :, 0]  # the beam runs along world x: local = world axes
    np.testing.assert_allclose(sf.model.structure.el_R[:, :, 0], [[1, 0, 0]] * 8, atol=1e-15)
    for side, res in ((0, sf.start), (1, sf.end)):
        for e in range(8):
            want = carried(w, [1.0, 0, 0], np.array([x[e, side], 0, 0]))
            got = sf.model.structure.el_R[e] @ res[e, :3], sf.model.structure.el_R[e] @ res[e, 3:]
            np.testing.assert_allclose(np.r_[got], want, rtol=0, atol=tol)
    # von Mises at the clamp, closed form for a circle
    A, I, J, c = math.pi * D**2 / 4, math.pi * D**4 / 64, math.pi * D**4 / 32, D / 2
    N, T = w[0], w[3]
    My, Mz = w[4] - 1.0 * w[2], w[5] + 1.0 * w[1]
    vm = math.sqrt((abs(N) / A + math.hypot(My, Mz) * c / I) ** 2 + 3 * (T * c / J) ** 2)
    stress = sf.von_mises()
    assert stress.shape == (8, 2)
    # each resultant within tol: sigma within tol (1/A + sqrt(2) c/I), tau within tol c/J
    assert stress[0, 0] == pytest.approx(vm, abs=tol * (1 / A + 2 * c / I + 2 * c / J))
    (link,) = pp.analysis.stress.link_stresses(m.layout, stress, sf.points)
    assert link.link == "beam" and link.max_von_mises_pa == stress[0, 0]
    assert link.at == (0.0, 0.0, 0.0) and link.yield_pa == 3.55e8
    assert link.safety_factor == 3.55e8 / stress[0, 0]


def test_cantilever_weight_moment_along_the_span():
    m = cantilever()
    d = quiet_deflection(m, gravity=True)
    sf = d.section_forces()
    w = STEEL.rho * math.pi * D**2 / 4 * 9.81
    tol = force_roundoff(m, d.x) * (1 + span(m)) + 1e-14 * w  # + the load's own rounding
    x = sf.points[:, :, 0]
    for side, res in ((0, sf.start), (1, sf.end)):
        rest = 1.0 - x[:, side]
        # gravity -z: the part beyond weighs w (L - x) down, its moment about the cut is +y
        np.testing.assert_allclose(res[:, 2], -w * rest, rtol=0, atol=tol)
        np.testing.assert_allclose(res[:, 4], w * rest**2 / 2, rtol=0, atol=tol)
        np.testing.assert_allclose(res[:, [0, 1, 3, 5]], 0, rtol=0, atol=tol)


def test_rotated_cantilever_has_the_same_section_forces():
    """The same beam along no world axis: its local resultants are the straight one's."""
    from test_closed_form_cantilever import L_ROTATED, RPY_ROTATED, rpy_matrix

    m = cantilever(name="cantilever_rotated")
    R = rpy_matrix(*RPY_ROTATED)
    w_local = np.array([120.0, 30.0, -45.0, 4.0, 1.5, -2.5])
    w = np.r_[R @ w_local[:3], R @ w_local[3:]]
    d = quiet_deflection(m, [("tip_frame", w)])
    sf = d.section_forces()
    tol = force_roundoff(m, d.x) * (1 + span(m))
    e_x = sf.model.structure.el_R[:, :, 0]
    np.testing.assert_allclose(e_x, np.tile(R[:, 0], (8, 1)), atol=1e-15)
    s = np.linspace(0, L_ROTATED, 9)[:-1]
    for e in range(8):  # in the element's axes, whatever its y, z: N, T and |M|, |V|
        want = carried(w_local, [L_ROTATED, 0, 0], np.array([s[e], 0, 0]))
        got = sf.start[e]
        assert got[0] == pytest.approx(want[0], abs=tol) and got[3] == pytest.approx(
            want[3], abs=tol
        )
        assert np.hypot(*got[1:3]) == pytest.approx(np.hypot(*want[1:3]), abs=tol)
        assert np.hypot(*got[4:6]) == pytest.approx(np.hypot(*want[4:6]), abs=tol)


def test_every_cut_of_a_serial_arm_carries_the_tool_wrench():
    m = pp.elastic_model("ur5", q=[0.3, -1.2, 1.5, -0.4, 0.7, 0.2])
    w = np.array([40.0, -25.0, 60.0, 3.0, -2.0, 1.0])
    d = quiet_deflection(m, [("tool0", w)])
    sf = d.section_forces()
    tool = m.structure.frame_point("tool0")
    world = sf.world()
    tol = force_roundoff(m, d.x) * (1 + span(m))
    assert len(world) >= 6 * 2
    for e in range(len(world)):
        for side in (0, 1):
            want = carried(w, tool, sf.points[e, side])
            np.testing.assert_allclose(world[e, side], want, rtol=0, atol=tol)
    # and the most loaded section of every link is one of its element ends
    stress = sf.von_mises()
    links = pp.analysis.stress.link_stresses(m.layout, stress, sf.points)
    assert {s.link for s in links} == set(sf.links)
    for s in links:
        assert s.max_von_mises_pa == stress[s.element, s.side] > 0


def test_the_pkm_platform_is_in_equilibrium_under_its_legs():
    m = pp.elastic_model("schoenflies_3t1r")
    lay = m.layout
    w = np.array([30.0, -20.0, 50.0, 2.0, 1.0, -4.0])
    d = quiet_deflection(m, [("tcp", w)])
    sf = d.section_forces()
    world = sf.world()
    tcp = m.structure.frame_point("tcp")
    platform = lay.body("platform")
    assert platform.kind == "rigid"
    # the distal links' last elements end at the platform's joints
    ends = [b.nodes[-1] for b in lay.bodies if b.name.endswith("_distal")]
    total = np.array(w)
    for node in ends:
        e = int(np.flatnonzero(lay.elements[:, 1] == node)[0])
        # the element's end section passes its resultant to the node, then to the platform
        total = total - carried(world[e, 1], m.structure.nodes[node], tcp)
    assert len(ends) == 4
    tol = force_roundoff(m, d.x) * (1 + span(m))
    np.testing.assert_allclose(total, 0, rtol=0, atol=tol)


@pytest.mark.parametrize(
    "section",
    [Circle(0.03), Tube(0.05, 0.004), Rectangle(0.04, 0.02), RectTube(0.05, 0.03, 0.003)],
    ids=lambda s: s.shape,
)
def test_section_peak_stresses(section):
    """Extreme fibres and torsional shear of each shape, from their formulas."""
    N, T, My, Mz = 1500.0, 40.0, -120.0, 75.0
    sigma, tau = section.peak_stresses(N, T, My, Mz)
    if section.shape in ("circle", "tube"):
        c = section.outer_size / 2
        assert sigma == pytest.approx(N / section.A + math.hypot(My, Mz) * c / section.Iy)
        assert tau == pytest.approx(T * c / section.J)
    else:
        w, h = section.width, section.height
        want = N / section.A + abs(My) * h / 2 / section.Iy + abs(Mz) * w / 2 / section.Iz
        assert sigma == pytest.approx(want)
        if section.shape == "rectangle":  # Roark: thin-strip limit 3 T / (a b^2), square 4.8
            a, b = max(w, h), min(w, h)
            assert tau == pytest.approx(T * (3 * a + 1.8 * b) / (a * a * b * b))
        else:  # Bredt: shear flow T / (2 Am) over the wall
            t = section.thickness
            assert tau == pytest.approx(T / (2 * (w - t) * (h - t) * t))
    # a thin strip and a square against the exact Saint-Venant values (Timoshenko & Goodier)
    strip = Rectangle(1.0, 0.01)
    assert strip.peak_stresses(0, 1.0, 0, 0)[1] * strip.width * 0.01**2 == pytest.approx(
        3.0, rel=0.01
    )
    square = Rectangle(1.0, 1.0)
    assert square.peak_stresses(0, 1.0, 0, 0)[1] == pytest.approx(1 / 0.208, rel=0.002)


def test_yield_strength_in_materials():
    assert MATERIALS["steel"].yield_strength == 2.35e8
    assert MATERIALS["cfrp"].yield_strength is None
    m = material_from_dict({"E": 7e10, "nu": 0.33, "rho": 2700, "yield_strength": 2.5e8})
    assert m.yield_strength == 2.5e8 and m.as_dict()["yield_strength"] == 2.5e8
    assert material_from_dict(m.as_dict()) == m
    for bad in (0.0, -1.0, float("nan"), "strong"):
        with pytest.raises(SpecError, match="yield_strength"):
            material_from_dict({"E": 7e10, "nu": 0.33, "rho": 2700, "yield_strength": bad})


def test_cli_static_and_dynamics_stress_json(capsys, tmp_path):
    import json

    from pkm_pin.cli import main

    assert (
        main(
            [
                "static",
                "ur5",
                "--frame",
                "tool0",
                "--wrench",
                "0 0 -100 0 0 0",
                "--stress",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)["stress"]
    assert len(out["elements"]) == 24
    e = out["elements"][0]
    assert set(e) == {"link", "start", "end", "forces_start", "forces_end"}
    assert len(e["forces_start"]) == 6 and len(e["start"]) == 3
    for s in out["links"]:
        assert set(s) == {"link", "max_von_mises_pa", "at", "yield_pa", "safety_factor"}
        assert s["safety_factor"] == s["yield_pa"] / s["max_von_mises_pa"]
    csv = tmp_path / "m.csv"
    argv = [*UR5_SHORT_MOTION, "--stress", "--json", "--csv", str(csv)]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"link", "max_von_mises_pa", "t_s", "yield_pa", "safety_factor"} <= set(
        out["stress"]["links"][0]
    )
    assert len(out["f1_hz"]) == out["n_samples"] and out["f1_range_hz"][0] > 0
    head = csv.read_text().splitlines()[0].split(",")
    assert "f1_hz" in head and head[-1].startswith("von_mises_pa_")
