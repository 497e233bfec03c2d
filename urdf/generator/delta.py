"""The Delta robot ``delta`` (3 translations): dimensions ``DL``, arms, U-S rod
parallelograms, the tree's spherical joint and the platform."""

from __future__ import annotations

import math

import numpy as np

from pkm_pin.spec import Tube

from .linalg import PI, Ry, Rz, clean, elbow, rpy_of, xyz_euler
from .model import Joint, Link, Loop, Mechanism, Parts
from .solids import disc, massless, mm, shaft_y, sphere, tube

DL = dict(
    R_base=0.20,  # actuated axes at R_base r_i, z = 0 (legs at 0, 120, 240 deg)
    L_arm=0.35,  # upper arm, actuated axis to the elbow bar axis
    arm=(Tube(0.050, 0.004), "aluminium"),
    w=0.10,  # parallelogram width: rod spacing along e (elbow bar and platform)
    bar=(0.015, 0.12, "aluminium"),  # elbow bar: solid shaft radius, length (along e)
    L_rod=0.80,  # forearm rods, joint centre to joint centre
    rod=(Tube(0.020, 0.002), "aluminium"),
    r_plat=0.06,  # rod lower ends at r_plat r_i +- w/2 e_i from the platform centre
    plat=(0.10, 0.012, "aluminium"),  # platform disc radius, thickness
    cross=(0.012, "steel"),  # universal-joint cross / ball housing: steel sphere radius
    z_home=-0.70,  # platform (tcp) height at home
    gamma0=PI / 3,  # rod inclination below the horizontal at q = 0
)

# --check: straight task paths from home to these corners (x, y, z (m))
DL_WORKSPACE = [(x, y, z) for x in (-0.25, 0.25) for y in (-0.25, 0.25) for z in (-0.6, -0.8)]


def dl_home(d: dict) -> dict:
    """Analytic home of a Delta leg in its leg plane (refined by Gauss-Newton).

    Returns:
        ``alpha`` arm angle below the horizontal and ``gamma`` rod angle below the
        horizontal (rad), with the tcp at (0, 0, z_home).
    """
    end = np.array([d["r_plat"], d["z_home"]])
    E = elbow(np.array([d["R_base"], 0.0]), d["L_arm"], end, d["L_rod"])
    rv = end - E
    return dict(alpha=math.atan2(-E[1], E[0] - d["R_base"]), gamma=math.atan2(-rv[1], -rv[0]))


def dl_rod_frame(d: dict) -> np.ndarray:
    """Rod frame (3, 3) in the elbow bar frame at q = 0 (x along the rod)."""
    return Rz(PI) @ Ry(d["gamma0"])


def dl_rod_end(psi: float, sy: float, d: dict) -> np.ndarray:
    """Lower end (3,) (m) of a rod of the leg at ``psi``, from the platform centre."""
    return Rz(psi) @ [d["r_plat"], sy * d["w"] / 2, 0]


def dl_arm(n: str, i: int, psi: float, d: dict, alpha: float) -> Parts:
    """Leg i's actuated revolute, upper arm tube and the elbow bar welded to its end.

    Args:
        n: Leg name ("leg1"...).
        i: Leg number (1..3).
        psi: Leg angle about z (rad).
        d: Dimensions (``DL``).
        alpha: Home arm angle below the horizontal (rad).
    """
    La = d["L_arm"]
    sec, mat = d["arm"]
    br, bl, bm = d["bar"]
    bar = shaft_y(
        f"{n}_elbow_bar",
        br,
        bl,
        bm,
        lambda m: (
            f"elbow bar: {bm} shaft r = {br * 1e3:g} mm along e, {bl} m long, "
            f"m = {m:.4f} kg, carries the two rod universal joints"
        ),
    )
    return Parts(
        [tube(f"{n}_upper_arm", La, sec, mat, toml=("section",)), bar],
        [
            Joint(
                f"{n}_actuated",
                "revolute",
                "base",
                f"{n}_upper_arm",
                clean(Rz(psi) @ [d["R_base"], 0, 0]),
                (0.0, 0.0, psi),
                (0, 1, 0),
                200.0,
                10.0,
                doc=f"{n} at psi = {math.degrees(psi):g} deg: actuated revolute, axis tangent "
                f"e_{i}; q > 0 lowers the arm",
            ),
            Joint(
                f"{n}_elbow_fix",
                "fixed",
                f"{n}_upper_arm",
                f"{n}_elbow_bar",
                (La, 0, 0),
                (0, 0, 0),
                doc=f"{n}: elbow bar welded to the arm end",
            ),
        ],
        guesses={f"{n}_actuated": alpha},
    )


def dl_rod(n: str, i: int, r: str, sy: float, d: dict, home: dict) -> Parts:
    """A forearm rod with its upper universal joint (two revolutes through a rigid cross).

    Args:
        n: Leg name.
        i: Leg number.
        r: Rod name ("leg1_rod1"...).
        sy: +1 or -1: side of the rod along e.
        d: Dimensions (``DL``).
        home: :func:`dl_home`.
    """
    cr, cm = d["cross"]
    sec, mat = d["rod"]
    return Parts(
        [
            sphere(f"{r}_cross", cr, cm, doc=lambda text: f"universal-joint cross: {text}"),
            tube(r, d["L_rod"], sec, mat),
        ],
        [
            Joint(
                f"{r}_u1",
                "revolute",
                f"{n}_elbow_bar",
                f"{r}_cross",
                (0, sy * d["w"] / 2, 0),
                rpy_of(dl_rod_frame(d)),
                (0, 1, 0),
                doc=f"{r}: universal joint, first axis // e_{i}",
            ),
            Joint(
                f"{r}_u2",
                "revolute",
                f"{r}_cross",
                r,
                (0, 0, 0),
                (0, 0, 0),
                (0, 0, 1),
                doc=f"{r}: universal joint, second axis normal to e_{i} and to the rod",
            ),
        ],
        guesses={f"{r}_u1": home["gamma"] + home["alpha"] - d["gamma0"]},
    )


def dl_tree_sphere(r: str, psi: float, d: dict, home: dict) -> Parts:
    """The spherical joint of rod ``r`` to the platform in the tree: three revolutes x, y, z
    through one point, with two massless intermediate balls.

    Massless: the other rods' spherical joints are loop joints without intermediate bodies,
    so masses here would break the three-fold symmetry of the machine.

    Args:
        r: Rod name (of leg 1).
        psi: Leg angle (rad).
        d: Dimensions (``DL``).
        home: :func:`dl_home`.
    """
    cr, cm = d["cross"]
    Rc = dl_rod_frame(d)
    R0 = (Rz(psi) @ Rc).T  # s-frame world aligned at q = 0 with the arm at 0 (nominal)
    what = "massless intermediate of the tree's spherical joint"
    links = [
        massless(sphere(f"{r}_ball1", cr, cm), f"{what} (first of three revolutes)"),
        massless(sphere(f"{r}_ball2", cr, cm), f"{what} (second of three revolutes)"),
    ]
    joints = [
        Joint(
            f"{r}_s1",
            "revolute",
            r,
            f"{r}_ball1",
            (d["L_rod"], 0, 0),
            rpy_of(R0),
            (1, 0, 0),
            doc=f"{r}: spherical joint to the platform as three revolutes (x)",
        ),
        Joint(
            f"{r}_s2",
            "revolute",
            f"{r}_ball1",
            f"{r}_ball2",
            (0, 0, 0),
            (0, 0, 0),
            (0, 1, 0),
            doc=f"{r}: spherical joint, second revolute (y)",
        ),
        Joint(
            f"{r}_s3",
            "revolute",
            f"{r}_ball2",
            "platform",
            (0, 0, 0),
            (0, 0, 0),
            (0, 0, 1),
            doc=f"{r}: spherical joint, third revolute (z) to the platform",
        ),
    ]
    # nominal (arm at 0, rod at gamma0) -> home: the rod turned by (gamma - gamma0)
    # about its u1 axis and the arm by alpha; platform world aligned at home
    alpha, gamma = home["alpha"], home["gamma"]
    Rrod = Rz(psi) @ Ry(alpha) @ Rc @ Ry(gamma + alpha - d["gamma0"])
    rel = (Rrod @ R0).T  # platform (world aligned) in the s-frame
    angles = xyz_euler(rel)
    return Parts(links, joints, guesses={f"{r}_s{k}": a for k, a in zip((1, 2, 3), angles)})


def dl_leg(i: int, d: dict, home: dict, first: np.ndarray) -> Parts:
    """Leg i (1..3) at psi = (i-1) 120 deg: arm, elbow bar and the two-rod parallelogram;
    leg 1's first rod reaches the platform in the tree, the others close with spherical
    loop joints (``first``: that rod's lower end from the platform centre, m)."""
    psi = (i - 1) * 2 * PI / 3
    n = f"leg{i}"
    parts = dl_arm(n, i, psi, d, home["alpha"])
    for j, sy in ((1, 1.0), (2, -1.0)):
        r = f"{n}_rod{j}"
        parts.add(dl_rod(n, i, r, sy, d, home))
        if (i, j) == (1, 1):
            parts.add(dl_tree_sphere(r, psi, d, home))
        else:
            parts.loops.append(
                Loop(
                    f"{r}_s",
                    "spherical",
                    r,
                    (d["L_rod"], 0, 0),
                    (0, 0, 0),
                    "platform",
                    clean(dl_rod_end(psi, sy, d) - first),
                    (0, 0, 0),
                    doc=f"{r}: spherical joint rod-platform (loop joint)",
                )
            )
    return parts


def dl_platform(d: dict, first: np.ndarray) -> Parts:
    """The platform disc (its frame at the lower joint of leg1_rod1, ``first`` from its
    centre, m) and the tcp frame at its centre."""
    pr, pt, pm = d["plat"]
    disk = disc(
        "platform",
        pr,
        pt,
        clean(-first),
        pm,
        doc=lambda m: (
            f"moving platform: aluminium disc r = {pr * 1e3:g} mm, "
            f"{pt * 1e3:g} mm thick, m = {m:.4f} kg; its frame is at the lower "
            f"joint of leg1_rod1"
        ),
    )
    return Parts(
        [disk, Link("tcp", doc="massless task frame at the platform centre")],
        [Joint("tcp_joint", "fixed", "platform", "tcp", clean(-first), (0, 0, 0))],
    )


def dl_doc(d: dict, home: dict) -> str:
    """The URDF comment of the Delta robot (architecture, dimensions, home)."""
    (arm, am), (rod, rm) = d["arm"], d["rod"]
    return f"""
Delta robot (3 translations): three legs at psi = 0, 120, 240 deg. Per leg: actuated revolute
(axis e tangent to the base circle) -> upper arm {d["L_arm"]} m ({am} tube
{mm(arm)} mm, flexible) -> elbow bar (rigid, welded) -> forearm:
spatial parallelogram of two rods {d["L_rod"]} m ({rm} tube {mm(rod)} mm,
flexible) {d["w"]} m apart along e.
Rod joints: upper end a universal joint (two revolutes in the tree, first axis // e, second
normal to e and the rod, through a small rigid cross), lower end a spherical joint. U-S rods
have no idle spin about their axis (an S-S rod would, and its elastic model a zero mode);
each rod still transmits only a force along its line, as in the S-S Delta.
Spanning tree: leg1_rod1 reaches the platform through a spherical joint written as three
revolutes x, y, z through one point with two small rigid intermediate bodies (ball housing,
ball); the other five rods close on the platform with spherical loop joints leg*_rod*_s.
Dimensions: base axes at {d["R_base"]} m from the centre (z = 0); rod lower ends at
{d["r_plat"]} r_i +- {d["w"] / 2} e_i m from the platform centre; platform disc r = \
{d["plat"][0]} m; U/S bodies:
steel spheres r = {d["cross"][0]} m.
Home: tcp at (0, 0, {d["z_home"]}) m, arms {math.degrees(home["alpha"]):.3f} deg below the \
horizontal,
rods {math.degrees(home["gamma"]):.3f} deg below the horizontal.
"""


def delta() -> Mechanism:
    """The Delta robot (3 translations): three legs with U-S rod parallelograms."""
    d = DL
    home = dl_home(d)
    first = dl_rod_end(0.0, 1.0, d)  # leg1_rod1's lower end from the platform centre
    base = disc(
        "base",
        0.30,
        0.03,
        (0, 0, 0.04),
        "aluminium",
        role="ground",
        doc="base plate r = 0.30 m, 0.03 m thick above the actuated axes (the clamped ground)",
    )
    parts = Parts([base]).add(
        *(dl_leg(i, d, home, first) for i in range(1, 4)), dl_platform(d, first)
    )
    sec, mat = d["rod"]
    return Mechanism(
        "delta",
        dl_doc(d, home),
        parts.links,
        parts.joints,
        parts.loops,
        [f"leg{i}_actuated" for i in range(1, 4)],
        "tcp",
        "x y z",
        {
            "home": ((0.0, 0.0, d["z_home"]), parts.guesses),
            "offset": ((0.08, -0.05, d["z_home"] - 0.05), None),
        },
        dict(material=mat, section=sec, elements=4),
        "Flexible: upper arms and rods (aluminium). Rigid: base (ground), elbow "
        "bars, U crosses,\nball bodies, platform. All joints passive except the "
        "three actuated base revolutes.",
    )
