"""The modelling rules of docs/modelling.md, one test each (issue 12 items 4 and 5).

Every reference is computed here from the URDF text, beam theory or a catalogue table copied
into this file: Euler-Bernoulli cantilever roots, the exact frequencies of a chain of linear
torsion elements, the compliance of a massless cantilever loaded through a rigid arm, the
one-degree-of-freedom pendulum ``sqrt(k / J) / (2 pi)``, counts of links and joints read with
an XML parser. The doc's tables are parsed and compared with the code's constants, so that
the doc cannot drift.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq
from tolerances import EPS, modes_roundoff, roundoff

import pkm_pin as pp
from pkm_pin.spec import defaults as embedded
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec, PointMass
from pkm_pin.spec.materials import MATERIALS, Material
from pkm_pin.spec.sections import Circle, Rectangle

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "modelling.md"
STEEL = Material.from_nu(2.1e11, 0.3, 7850.0)
#: first root of cos(x) cosh(x) = -1 (the "1.875" of f1 = 1.875^2 / (2 pi) sqrt(EI / rho A L^4))
BETA1 = brentq(lambda x: np.cos(x) * np.cosh(x) + 1.0, 1.0, 3.0, xtol=1e-15, rtol=1e-15)

INERTIAL = """<inertial><origin xyz="{c}"/><mass value="{m}"/>
      <inertia ixx="{i[0]}" iyy="{i[1]}" izz="{i[2]}" ixy="0" ixz="0" iyz="0"/></inertial>"""


def _link(name, mass=None, com="0 0 0", inertia=(1e-3, 1e-3, 1e-3)):
    body = "" if mass is None else INERTIAL.format(c=com, m=mass, i=inertia)
    return f'<link name="{name}">{body}</link>\n'


def _joint(name, parent, child, xyz="0 0 0", kind="revolute", axis="0 0 1", effort=100.0):
    limit = (
        f'<limit lower="-3" upper="3" effort="{effort}" velocity="1"/>'
        if kind in ("revolute", "prismatic")
        else ""
    )
    ax = f'<axis xyz="{axis}"/>' if kind != "fixed" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}"/>{ax}{limit}</joint>\n'
    )


def _urdf(tmp_path, name, parts):
    path = tmp_path / f"{name}.urdf"
    path.write_text(f'<?xml version="1.0"?>\n<robot name="{name}">\n{"".join(parts)}</robot>\n')
    return pp.load_robot(path, geometry=False)


def _modes_roundoff(model, modes):
    """Relative round-off bound of each computed eigenvalue (tests/tolerances.py)."""
    return modes_roundoff(model.K, model.M, modes.eigenvalues, modes.vectors)


def _steel(**kw):
    base = dict(material=STEEL, section=Circle(0.02), elements=4, mass="material")
    return LinkSpec(**{**base, **kw})


# ------------------------------------------------------------------ which links are flexible
def _arm(tmp_path, flange=False):
    """base -j1-> upper (0.4 m along x) -j2-> fore (massless tool 0.3 m along x; with
    ``flange``, a 0.5 kg flange on a fixed joint 0.2 m along x)."""
    parts = [
        _link("base"),
        _link("upper", 2.0, "0.2 0 0"),
        _link("fore", 1.5, "0.1 0.02 0"),
        _link("tool"),
        _joint("j1", "base", "upper"),
        _joint("j2", "upper", "fore", "0.4 0 0"),
        _joint("tool_fix", "fore", "tool", "0.3 0 0", kind="fixed"),
    ]
    if flange:
        parts += [
            _link("flange", 0.5, "0.05 0 0.01"),
            _joint("flange_fix", "fore", "flange", "0.2 0 0", kind="fixed"),
        ]
    return _urdf(tmp_path, "arm", parts)


def test_terminal_link_without_tip_is_rigid(tmp_path):
    arm = _arm(tmp_path)
    lay = pp.build_layout(arm, ElasticSpec(defaults=_steel()))
    assert lay.body("upper").kind == "flexible" and lay.body("fore").kind == "rigid"
    # the rigid body is one node at the URDF centre of mass (0.4 + 0.1, 0.02, 0) with its mass
    node = lay.body("fore").nodes[0]
    model = pp.build_model(lay, np.zeros(2))
    # sums of URDF offsets at q = 0 (identity rotations): a few ulps of 0.5 m
    np.testing.assert_allclose(model.structure.nodes[node], [0.5, 0.02, 0.0], rtol=0, atol=4 * EPS)
    assert lay.rigid_mass[list(lay.rigid_nodes).index(node)] == 1.5
    # with a tip it is a beam to that frame: 4 elements from j2's origin to the tool (0.3 m)
    lay = pp.build_layout(arm, ElasticSpec(defaults=_steel(), links={"fore": {"tip": "tool"}}))
    fore = lay.body("fore")
    assert fore.kind == "flexible" and len(fore.nodes) == 1 + 4
    # made flexible explicitly without a tip: an error, not a silent rigid body
    with pytest.raises(pp.errors.SpecError, match="terminal"):
        pp.build_layout(arm, ElasticSpec(defaults=_steel(), links={"fore": {"flexible": True}}))


def test_fixed_joint_children_are_rigid_bodies_under_flexible_defaults(tmp_path):
    """The flange (fixed joint, 0.5 kg) stays a rigid body with its URDF mass and centre of
    mass though [defaults] says flexible; being a body, it is a beam end of its parent."""
    arm = _arm(tmp_path, flange=True)
    lay = pp.build_layout(arm, ElasticSpec(defaults=_steel(flexible=True)))
    flange = lay.body("flange")
    assert flange.kind == "rigid" and flange.name == "flange"
    i = list(lay.rigid_nodes).index(flange.nodes[0])
    assert lay.rigid_mass[i] == 0.5  # its own URDF mass, not merged into fore
    model = pp.build_model(lay, np.zeros(2))
    # sums of URDF offsets at q = 0 (identity rotations): a few ulps of 0.65 m
    nodes = model.structure.nodes
    np.testing.assert_allclose(nodes[flange.nodes[0]], [0.65, 0, 0.01], rtol=0, atol=4 * EPS)
    # the massless tool is a frame on its parent body, not a body
    assert "tool" in lay.body("fore").links and lay.body("tool").name == "fore"
    fore = lay.body("fore")  # a beam of 4 elements from j2 to the flange's joint, 0.2 m
    assert fore.kind == "flexible" and len(fore.nodes) == 1 + 4
    np.testing.assert_allclose(nodes[fore.nodes[-1]], [0.6, 0, 0], rtol=0, atol=4 * EPS)
    # made flexible explicitly, a fixed-joint child is a beam on its parent's joint
    spec = ElasticSpec(defaults=_steel(), links={"flange": {"flexible": True, "tip": "tool"}})
    assert pp.build_layout(arm, spec).body("flange").kind == "flexible"


# ------------------------------------------------------------------ loop points, composites
def test_loop_joint_points_are_beam_ends(tmp_path):
    from fourbar import fourbar_urdf

    path, q, loop = fourbar_urdf(tmp_path / "fourbar.urdf")
    robot = pp.load_robot(path, geometry=False)
    spec = ElasticSpec(defaults=_steel(elements=3), joint_default=JointSpec("passive"))
    lay = pp.build_layout(robot, spec, loops=[loop])
    model = pp.build_model(lay, q)
    rocker = lay.body("rocker")
    # the rocker is terminal in the tree: its only beam runs to the loop-joint point, 0.6 m
    # along its x axis, in 3 elements
    assert rocker.kind == "flexible" and len(rocker.nodes) == 1 + 3
    data = robot.model.createData()
    import pinocchio as pin

    pin.framesForwardKinematics(robot.model, data, q)
    M = data.oMi[robot.model.getJointId("j3")]
    end = M.act(np.array([0.6, 0.0, 0.0]))
    # one placement two ways, and the closed-form closing angles (a well-conditioned circle
    # intersection, h / b = 0.75): three SE3 products of links < 1 m, a few eps each
    close = dict(rtol=0, atol=20 * EPS)
    np.testing.assert_allclose(model.structure.nodes[rocker.nodes[-1]], end, **close)
    np.testing.assert_allclose(end[:2], [0.7, 0.0], **close)  # the ground pivot (d, 0)
    conn = next(c for c in lay.connections if c.kind == "loop")
    assert rocker.nodes[-1] in (conn.node_a, conn.node_b)


def _massless_chains(urdf: Path) -> tuple[list[list[str]], set[str]]:
    """Maximal chains of massless links between two movable joints, from the URDF text: the
    joints of each chain and the massless links inside them."""
    root = ET.parse(urdf).getroot()
    massless = {
        l.get("name")
        for l in root.iter("link")
        if l.find("inertial") is None or float(l.find("inertial/mass").get("value")) == 0.0
    }
    parent = {j.find("child").get("link"): j for j in root.iter("joint")}
    children: dict[str, list] = {}
    for j in root.iter("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j)

    def inner(link):
        kids = children.get(link, [])
        movable = parent.get(link) is not None and parent[link].get("type") != "fixed"
        return link in massless and movable and len(kids) == 1 and kids[0].get("type") != "fixed"

    chains, links = [], set()
    for link in sorted(massless):
        if inner(link) and not inner(parent[link].find("parent").get("link")):
            chain = [parent[link].get("name")]
            while inner(link):
                links.add(link)
                j = children[link][0]
                chain.append(j.get("name"))
                link = j.find("child").get("link")
            chains.append(chain)
    return chains, links


def test_massless_links_between_movable_joints_merge_into_a_composite_joint(tmp_path):
    """A spherical joint written as three revolutes (x, y, z) through two massless links, each
    revolute elastic with k: the rigid body hung at its centre of mass has the three torsional
    frequencies sqrt(k / I_axis) / (2 pi)."""
    I = (0.04, 0.05, 0.07)
    k = 300.0
    ball = _urdf(
        tmp_path,
        "ball",
        [
            _link("base"),
            _link("m1"),
            _link("m2"),
            _link("body", 3.0, "0 0 0", I),
            _joint("sx", "base", "m1", "0.1 0.2 0.3", axis="1 0 0"),
            _joint("sy", "m1", "m2", axis="0 1 0"),
            _joint("sz", "m2", "body", axis="0 0 1"),
        ],
    )
    elastic = JointSpec("elastic", k)
    spec = ElasticSpec(defaults=_steel(), joints={"sx": elastic, "sy": elastic, "sz": elastic})
    lay = pp.build_layout(ball, spec)
    assert [b.name for b in lay.bodies] == ["ground", "body"]  # m1, m2 are no bodies
    (conn,) = lay.connections
    assert conn.ndof == 3 and len(conn.chain) == 3
    model = pp.build_model(lay, np.zeros(3))
    modes = pp.compute_modes(model, 3)
    ref = np.sort(np.sqrt(k / np.array(I)) / (2 * np.pi))
    # f errs by half its eigenvalue's round-off (tests/tolerances.py)
    rtol = 0.5 * _modes_roundoff(model, modes).max()
    np.testing.assert_allclose(modes.frequencies_hz, ref, rtol=rtol, atol=0)
    # the shipped Delta: its ball links are such chains (counted from the URDF text)
    delta = pp.load_robot("delta", geometry=False)
    chains, inner_links = _massless_chains(delta.urdf_path)
    assert chains and all(len(c) == 3 for c in chains)
    lay = pp.build_layout(delta, pp.resolve_spec(delta))
    composite = [c for c in lay.connections if c.kind == "joint" and len(c.chain) > 1]
    names = [[delta.model.names[j] for j in c.chain] for c in composite]
    assert sorted(names) == sorted(chains)
    assert all(c.ndof == 3 for c in composite)  # passive: one spherical joint each
    assert not {b.name for b in lay.bodies} & inner_links  # the ball links are no bodies


# ------------------------------------------------------------------ point masses
def test_point_mass_attaches_by_a_rigid_offset_to_the_nearest_node(tmp_path):
    """A massless cantilever (L = 1 m, 4 elements: nodes every 0.25 m) carries a point mass at
    a frame 0.4 m from the clamp. It is tied to the nearest node (a = 0.5 m) by a rigid arm
    e = -0.1 m: bending stiffness at the mass EI / (a^3/3 + a^2 e + a e^2), not EI / (0.4^3/3)
    (1.5 % apart); axial EA / a."""
    beam = _urdf(
        tmp_path,
        "cant",
        [
            _link("base"),
            _link("beam", 1.0, "0.5 0 0"),
            _link("tip"),
            _link("mid"),
            _joint("j1", "base", "beam"),
            _joint("tip_fix", "beam", "tip", "1 0 0", kind="fixed"),
            _joint("mid_fix", "beam", "mid", "0.4 0 0", kind="fixed"),
        ],
    )
    massless = Material(E=STEEL.E, G=STEEL.G, rho=0.0)
    sec, m = Circle(0.02), 2.0
    spec = ElasticSpec(
        defaults=_steel(material=massless, section=sec, tip="tip"),
        masses=(PointMass("mid", m),),
    )
    model = pp.build_model(pp.build_layout(beam, spec), np.zeros(1))
    modes = pp.compute_modes(model, 3)
    a, e = 0.5, -0.1
    EI = STEEL.E * sec.Iy
    k_bend = EI / (a**3 / 3 + a**2 * e + a * e**2)
    k_axial = STEEL.E * sec.A / a
    ref = np.sqrt(np.array([k_bend, k_bend, k_axial]) / m) / (2 * np.pi)
    # cubic elements are exact under end loads: round-off only, the eigenvalue's (half of it
    # in f) and the massless beam's stiffness at the mass, a solve with K (10 eps cond)
    tol = (0.5 * _modes_roundoff(model, modes) + roundoff(model.K)) * ref
    assert np.all(np.abs(modes.frequencies_hz - ref) <= tol), modes.frequencies_hz / ref - 1
    exact_position = np.sqrt(EI / (0.4**3 / 3) / m) / (2 * np.pi)
    assert abs(modes.frequencies_hz[0] / exact_position - 1) > 5e-3  # the rule is visible


# ------------------------------------------------------------------ sections
def _cantilever(tmp_path, along):
    """A 1 m cantilever along link axis ``along`` (x, y or z), clamped through locked j1."""
    xyz = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}[along]
    com = {"x": "0.5 0 0", "y": "0 0.5 0", "z": "0 0 0.5"}[along]
    return _urdf(
        tmp_path,
        f"cant_{along}",
        [
            _link("base"),
            _link("beam", 1.0, com),
            _link("tip"),
            _joint("j1", "base", "beam"),
            _joint("tip_fix", "beam", "tip", xyz, kind="fixed"),
        ],
    )


def _bending_by_direction(modes, n=2):
    """{axis index: lowest frequency of the modes whose tip translation lies along it}."""
    out = {}
    for k in range(modes.count):
        t = modes.nodal[k][-1, :3]
        axis = int(np.argmax(np.abs(t)))
        # decoupled planes: the others at the shapes' round-off (< 1e-10), far below 1e-6
        if np.abs(t[axis]) > 1e6 * np.delete(np.abs(t), axis).max(initial=0):
            out.setdefault(axis, modes.frequencies_hz[k])
    return out


@pytest.mark.parametrize(
    "along, width_axis", [("x", 1), ("z", 0), ("y", 0)], ids=["beam-x", "beam-z", "beam-y"]
)
def test_rectangle_width_lies_along_local_y_and_rotating_it_swaps_the_bending_pair(
    tmp_path, along, width_axis
):
    """Rectangle w x h: bending that moves the tip along local y (the link axis least aligned
    with the beam; ties to the first of x, y, z) uses Iz = h w^3 / 12. Swapping w and h turns
    the section by 90 degrees: the two bending frequencies swap, each matching the cantilever
    f1 = beta1^2 / (2 pi) sqrt(E I / (rho A L^4)) of its own axis."""
    robot = _cantilever(tmp_path, along)
    w, h, L = 0.03, 0.012, 1.0
    other = ({0, 1, 2} - {width_axis, "xyz".index(along)}).pop()
    # 16 Hermite cubics with consistent mass: f1 errs from above by (beta1 h)^4 / 1440 to
    # leading order (1.3e-7; the next order is -0.15 % of it), plus f1's round-off
    lead = (BETA1 / 16) ** 4 / 1440
    got, er = {}, 0.0
    for sec in (Rectangle(w, h), Rectangle(h, w)):
        spec = ElasticSpec(defaults=_steel(section=sec, elements=16, tip="tip"))
        model = pp.build_model(pp.build_layout(robot, spec), np.zeros(1))
        modes = pp.compute_modes(model, 4)
        f = _bending_by_direction(modes)
        er = max(er, _modes_roundoff(model, modes).max())
        sw, sh = sec.width, sec.height  # width along local y
        A = sw * sh
        for axis, I in ((width_axis, sh * sw**3 / 12), (other, sw * sh**3 / 12)):
            ref = BETA1**2 / (2 * np.pi) * np.sqrt(STEEL.E * I / (STEEL.rho * A * L**4))
            err = f[axis] / ref - 1
            assert abs(err - lead) <= 0.05 * lead + 0.5 * er, (sec, axis, err / lead)
        got[sec.width] = (f[width_axis], f[other])
    # swapped to the eigensolver's round-off: half an eigenvalue's in each of the two models
    np.testing.assert_allclose(got[w], got[h][::-1], rtol=er, atol=0)
    # the pair really differs: the FE errors of both are the same function of beta h, so
    # the ratio is sqrt(Iz / Iy) = w / h to round-off
    assert got[w][0] / got[w][1] == pytest.approx(w / h, rel=er, abs=0)


def test_torsional_inertia_uses_the_polar_moment_Iy_plus_Iz(tmp_path):
    """Rectangle w x h on a 1 m cantilever, N = 4 linear torsion elements: the exact discrete
    frequencies w_n^2 = 6 c^2 / h^2 (1 - cos t_n) / (2 + cos t_n), t_n = (2n-1) pi / (2N),
    with c^2 = G J / (rho Ip) and Ip = w h (w^2 + h^2) / 12 (not J: 30 % apart here)."""
    robot = _cantilever(tmp_path, "x")
    w, hgt, N, L = 0.03, 0.012, 4, 1.0
    sec = Rectangle(w, hgt)
    spec = ElasticSpec(defaults=_steel(section=sec, elements=N, tip="tip"))
    model = pp.build_model(pp.build_layout(robot, spec), np.zeros(1), condensation="none")
    modes = pp.compute_modes(model, model.n_dofs)
    # torsion decouples: the other components at the shapes' round-off (< 1e-10)
    idx = [
        k
        for k in range(modes.count)
        if np.abs(modes.nodal[k][:, 3]).max() > 1e6 * np.abs(np.delete(modes.nodal[k], 3, 1)).max()
    ]
    torsion = modes.frequencies_hz[idx]
    Ip = w * hgt * (w**2 + hgt**2) / 12
    assert abs(sec.J / Ip - 1) > 0.2
    c = np.sqrt(STEEL.G * sec.J / (STEEL.rho * Ip))
    t = (2 * np.arange(1, N + 1) - 1) * np.pi / (2 * N)
    ref = np.sqrt(6 * c**2 / (L / N) ** 2 * (1 - np.cos(t)) / (2 + np.cos(t))) / (2 * np.pi)
    # exact discrete frequencies: round-off only, half the eigenvalue's per mode (these high
    # modes of the shift-invert solve: up to 2e-10, tests/tolerances.modes_roundoff)
    tol = 0.5 * _modes_roundoff(model, modes)[idx] * ref
    assert np.all(np.abs(torsion - ref) <= tol), torsion / ref - 1


# ------------------------------------------------------------------ stars and urdf mass
def _star(tmp_path):
    """hub (4 kg) on j1 with two child links at 0.3 m (x) and 0.5 m (y) from its origin."""
    return _urdf(
        tmp_path,
        "star",
        [
            _link("base"),
            _link("hub", 4.0, "0.1 0.1 0"),
            _link("left", 1.0, "0.05 0 0"),
            _link("right", 1.0, "0.05 0 0"),
            _joint("j1", "base", "hub"),
            _joint("j2", "hub", "left", "0.3 0 0"),
            _joint("j3", "hub", "right", "0 0.5 0"),
        ],
    )


def test_elements_count_per_branch_of_a_star_and_urdf_mass_is_one_density(tmp_path):
    star = _star(tmp_path)
    n_el = 3
    spec = ElasticSpec(
        defaults=_steel(elements=n_el, flexible=False),
        links={"hub": {"flexible": True, "mass": "urdf"}},
    )
    lay = pp.build_layout(star, spec)
    model = pp.build_model(lay, np.zeros(3))
    hub = lay.body("hub")
    branches = {"left": [0.3, 0, 0], "right": [0, 0.5, 0]}
    assert len(hub.nodes) == 1 + n_el * len(branches)
    nodes = model.structure.nodes
    mine = np.isin(lay.elements[:, 0], hub.nodes)
    els = lay.elements[mine]
    assert len(els) == n_el * len(branches)
    lengths = np.linalg.norm(nodes[els[:, 1]] - nodes[els[:, 0]], axis=1)
    masses = lay.el_props["rho"][mine] * lay.el_props["A"][mine] * lengths
    total = 0.3 + 0.5
    for end, (name, p) in zip((0.3, 0.5), branches.items()):
        d = np.asarray(p) / np.linalg.norm(p)
        on = np.abs(nodes[els[:, 1]] @ d) > 1e-9  # >= 0.1 m on the branch, ~0 off it
        assert on.sum() == n_el, name
        # node coordinates up to 0.5 m differenced over 0.1 .. 0.17 m: a few ulps lost to the
        # cancellation; the masses are products and a sum of 3 more
        np.testing.assert_allclose(lengths[on], end / n_el, rtol=20 * EPS, atol=0)
        # one density over the total length: branch mass = m L_i / sum L
        np.testing.assert_allclose(masses[on].sum(), 4.0 * end / total, rtol=20 * EPS, atol=0)


# ------------------------------------------------------------------ the doc's tables
def _table(title: str) -> list[list[str]]:
    """Rows (cells stripped) of the first markdown table after the line containing ``title``."""
    lines = DOC.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if title in line)
    rows, seen = [], False
    for line in lines[start + 1 :]:
        if line.startswith("|"):
            seen = True
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not set("".join(cells)) <= set("-: "):
                rows.append(cells)
        elif seen:
            break
    return rows[1:]  # without the header


def test_doc_tables_equal_the_code():
    """docs/modelling.md §6 and §7: LinkSpec defaults, embedded defaults, presets, catalogue."""
    ls = LinkSpec()
    rows = dict(_table("**`LinkSpec()`**"))
    sec = ls.section
    assert rows == {
        "flexible": str(ls.flexible).lower(),
        "material": ls.material.name,
        "section": f"{sec.shape} {sec.outer_diameter:g} x {sec.thickness:g} m",
        "elements": str(ls.elements),
        "mass": ls.mass,
        "tip": "none" if ls.tip is None else ls.tip,
        "rotary_inertia": str(ls.rotary_inertia).lower(),
        "beam": ls.beam,
    }
    rows = dict(_table("**Embedded defaults**"))
    assert rows == {
        "material": embedded.DEFAULT_MATERIAL,
        "elements per segment": str(embedded.DEFAULT_ELEMENTS),
        "mass mode": "urdf",
        "outer diameter / collision extent": f"{embedded.COLLISION_SHARE:g}",
        "beam length / outer diameter without geometry": f"{embedded.LENGTH_PER_DIAMETER:g}",
        "outer diameter range (m)": " ".join(f"{v:g}" for v in embedded.DIAMETER_RANGE),
        "outer diameter / wall thickness": f"{embedded.DIAMETER_PER_WALL:g}",
        "minimum tip distance (m)": f"{embedded.MIN_TIP:g}",
        "joints": "locked",
    }
    # the embedded defaults really use those values (a link of the ur5, from its geometry)
    ur5 = pp.load_robot("ur5", geometry=False)
    spec = pp.default_spec(ur5)
    assert spec.defaults.mass == "urdf" and spec.defaults.elements == embedded.DEFAULT_ELEMENTS
    assert spec.defaults.material == MATERIALS[embedded.DEFAULT_MATERIAL]
    tube = spec.links["upper_arm_link"]["section"]
    assert tube.thickness == tube.outer_diameter / embedded.DIAMETER_PER_WALL  # that expression
    presets = {r[0]: r[1:] for r in _table("**Material presets**")}
    assert set(presets) == set(MATERIALS) - {"aluminum"}
    assert MATERIALS["aluminum"] is MATERIALS["aluminium"]
    for name, row in presets.items():
        E, nu, G, rho = (float(v) for v in row[:4])
        m = MATERIALS[name]
        assert (E, rho) == (m.E, m.rho), name
        assert (None if row[4] == "-" else float(row[4])) == m.yield_strength, name
        # nu and G printed to 6 significant digits: off by half a unit of the 6th, <= 5e-6
        printed = dict(rel=5e-6, abs=0)
        assert nu == pytest.approx(m.nu, **printed) and G == pytest.approx(m.G, **printed), name
    from pkm_pin.spec.joint_stiffness import CATALOGUE, POWER_LAW

    cat = [tuple(float(v) for v in r) for r in _table("**Catalogue data.**")]
    assert cat == [tuple(float(v) for v in row) for row in CATALOGUE]
    text = DOC.read_text()
    a, b = (float(v) for v in re.search(r"a = ([\d.]+), b = ([\d.]+)", text).groups())
    printed = dict(rel=5e-6, abs=0)  # 6 significant digits
    assert a == pytest.approx(POWER_LAW[0], **printed) and b == pytest.approx(
        POWER_LAW[1], **printed
    )


# ------------------------------------------------------------------ joint compliance (item 5)
#: (limit for repeated peak torque (N m), K1 (N m/rad)) of Harmonic Drive CSF sizes 14-40,
#: ratio 100 (rating table) and 80 and above (torsional stiffness table): docs/modelling.md §7
CSF = [(28, 0.47e4), (54, 1.0e4), (82, 1.6e4), (157, 3.1e4), (333, 6.7e4), (647, 13e4)]


def _law():
    """``k(T) = a T^b`` fitted here, least squares on the logs (np.linalg.lstsq)."""
    T, k = np.log(np.array(CSF, float)).T
    (log_a, b), *_ = np.linalg.lstsq(np.column_stack([np.ones_like(T), T]), k, rcond=None)
    return lambda effort: math.exp(log_a) * effort**b


def _law_rtol():
    """Relative round-off bound of two least-squares fits of the law (here and the package's
    np.polyfit): a backward-stable solve of ``A x ~ y`` (A = [1, log T], 6 x 2) moves x by
    ``10 eps (cond |x| + cond^2 |r| / |A|)``, ``log k`` by that times ``1 + log T`` (2e-12
    each; cond(A) = 24, residual 0.08)."""
    T, k = np.log(np.array(CSF, float)).T
    A = np.column_stack([np.ones_like(T), T])
    x, *_ = np.linalg.lstsq(A, k, rcond=None)
    c, r = np.linalg.cond(A), np.linalg.norm(k - A @ x)
    dx = 10 * EPS * (c * np.linalg.norm(x) + c**2 * r / np.linalg.norm(A, 2))
    return 2 * dx * (1 + math.log(max(t for t, _ in CSF) * 10))


def _efforts(urdf: Path) -> dict[str, float]:
    """Effort limits (N m) of the revolute joints, read from the URDF text."""
    return {
        j.get("name"): float(j.find("limit").get("effort"))
        for j in ET.parse(urdf).getroot().iter("joint")
        if j.get("type") in ("revolute", "continuous") and j.find("limit") is not None
    }


@pytest.fixture(scope="module")
def ur5():
    return pp.load_robot("ur5", geometry=True)


def test_limit_stiffness_is_the_power_law_of_the_catalogue(ur5):
    law = _law()
    efforts = _efforts(ur5.urdf_path)
    spec = pp.default_spec(ur5, joints="elastic-from-limits")
    assert set(spec.joints) == set(efforts) and len(efforts) == 6
    for name, T in efforts.items():
        js = spec.joints[name]
        stiffness = pytest.approx((law(T),), rel=_law_rtol(), abs=0)
        assert js.state == "elastic" and js.stiffness == stiffness
    # the law goes through the catalogue within the doc's 5.3 % (5.21 %, fits to ~1e-12)
    assert max(abs(law(T) / k - 1) for T, k in CSF) < 0.053
    # everything else is the locked default spec
    locked = pp.default_spec(ur5)
    assert spec.links == locked.links and spec.defaults == locked.defaults and not locked.joints
    assert pp.resolve_spec(ur5, joints="elastic-from-limits") == spec


def test_elastic_joints_lower_every_frequency(ur5):
    """Locked joints are the infinite-stiffness limit: every frequency of the elastic-joint
    model lies below the locked one (same beams, condensation none: nested subspaces)."""
    lowest = {}
    for joints in ("locked", "elastic-from-limits"):
        layout = pp.build_layout(ur5, pp.default_spec(ur5, joints=joints))
        model = pp.build_model(layout, ur5.q0, condensation="none")
        lowest[joints] = pp.compute_modes(model, 8).frequencies_hz
    # every mode 44 % or more lower: far from the round-off
    assert np.all(lowest["elastic-from-limits"] < lowest["locked"])
    assert lowest["elastic-from-limits"][0] < 0.5 * lowest["locked"][0]  # gears dominate


def test_pendulum_on_an_elastic_joint(tmp_path):
    """A rigid link (m = 2 kg, centre of mass 0.3 m from the axis, Izz = 0.01 kg m^2) on one
    revolute joint of effort 120 N m: f = sqrt(k / J) / (2 pi), J = Izz + m r^2, k = a T^b."""
    m, r, Izz, T = 2.0, 0.3, 0.01, 120.0
    robot = _urdf(
        tmp_path,
        "pendulum",
        [
            _link("base"),
            _link("arm", m, f"{r} 0 0", (0.001, 0.01, Izz)),
            _joint("hinge", "base", "arm", effort=T),
        ],
    )
    spec = pp.default_spec(robot, joints="elastic-from-limits")
    lay = pp.build_layout(robot, spec)
    assert lay.body("arm").kind == "rigid"  # terminal, no tip frame: a rigid link
    model = pp.build_model(lay, np.zeros(1))
    modes = pp.compute_modes(model, 1)
    J = Izz + m * r**2
    # f = sqrt(k / J): half the law's round-off and half the eigenvalue's (J to a few eps)
    rtol = 0.5 * (_law_rtol() + _modes_roundoff(model, modes)[0]) + 4 * EPS
    assert modes.frequencies_hz[0] == pytest.approx(
        math.sqrt(_law()(T) / J) / (2 * math.pi), rel=rtol, abs=0
    )


def test_prismatic_and_unlimited_joints_stay_locked_and_are_named(tmp_path):
    from pkm_pin.spec.joint_stiffness import limit_stiffness

    robot = _urdf(
        tmp_path,
        "mixed",
        [
            _link("base"),
            _link("a", 1.0, "0.2 0 0"),
            _link("b", 1.0, "0.2 0 0"),
            _link("c", 1.0, "0.2 0 0"),
            _joint("slide", "base", "a", kind="prismatic", axis="1 0 0"),
            _joint("turn", "a", "b", "0.4 0 0", effort=50.0),
            _joint("free_turn", "b", "c", "0.4 0 0", kind="continuous"),
        ],
    )
    est = limit_stiffness(robot)
    assert set(est.stiffness) == {"turn"}
    assert "prismatic" in est.kept["slide"] and "effort" in est.kept["free_turn"]
    note = est.note()
    assert "slide" in note and "free_turn" in note and "upper bounds" in note
    spec = pp.default_spec(robot, joints="elastic-from-limits")
    assert set(spec.joints) == {"turn"}  # the others follow the default rule: locked


def test_cli_notes_and_refusals(capsys, tmp_path):
    from pkm_pin.cli import main
    from pkm_pin.cli.joint_options import JOINT_CHOICES
    from pkm_pin.spec.joint_stiffness import JOINT_MODELS

    assert JOINT_CHOICES == JOINT_MODELS

    assert main(["modes", "ur5", "--count", "2", "--json"]) == 0
    err = capsys.readouterr().err
    assert err.count("note:") == 1 and "locked joints give upper bounds" in err
    assert main(["modes", "ur5", "--count", "2", "--joints", "elastic-from-limits"]) == 0
    err = capsys.readouterr().err
    assert "2.89e+04 N m/rad" in err and "elbow_joint 150 N m" in err
    toml = tmp_path / "s.toml"
    toml.write_text("[defaults]\nflexible = false\n")
    for args in (["ur5", "--spec", str(toml)], ["five_bar"]):
        assert main(["modes", *args, "--joints", "elastic-from-limits"]) == 2
        assert "embedded defaults only" in capsys.readouterr().err
    with pytest.raises(pp.errors.OptionError, match="embedded defaults only"):
        pp.resolve_spec(pp.load_robot("ur5", geometry=False), toml, joints="elastic-from-limits")


def test_one_call_helpers_take_the_joint_model():
    """``pp.modes(robot, joints="elastic-from-limits")`` is the spec of
    ``default_spec(robot, joints=...)``: the same frequencies; refused on a built layout."""
    robot = pp.load_robot("ur5")
    ref = pp.compute_modes(
        pp.build_model(
            pp.build_layout(robot, pp.default_spec(robot, joints="elastic-from-limits"))
        ),
        3,
    ).frequencies_hz
    got = pp.modes("ur5", count=3, joints="elastic-from-limits").frequencies_hz
    np.testing.assert_array_equal(got, ref)
    assert got[0] < 0.5 * pp.modes("ur5", count=1).frequencies_hz[0]
    layout = pp.build_layout(robot, pp.default_spec(robot))
    with pytest.raises(pp.errors.OptionError, match="built layout"):
        pp.modes(layout, joints="elastic-from-limits")
