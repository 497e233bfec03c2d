"""The legs of the Schoenflies-motion (3T1R) machine: dimensions ``S3`` (with the design
notes), the analytic home, and each leg's arm, Pi joint and distal link."""

from __future__ import annotations

import math

import numpy as np

from pkm_pin.spec import Tube

from .linalg import PI, Ry, Rz, clean, elbow, rpy_of
from .model import Joint, Link, Loop, Parts
from .solids import box, tube

# Dimensions (m). Leg i sits at psi_i = (i-1) 90 deg; its leg frame has x radial outward
# (r_i), y tangent to the base circle (e_i, the axis of the actuated and Pi joints), z up.
# Design notes (checked with --check and with pkm_pin's elastic model while choosing them):
# - the distal link absorbs the platform motion tangent to its leg by swinging about the two
#   vertical axes; it must be long compared with the platform offset p_plat[1] plus the
#   workspace half width (0.35 m against 0.10 + 0.20 m), else a leg reaches a serial
#   singularity (distal link tangent to the base circle) a few cm from home;
# - the couplers are inclined ~45 deg at home: with steep couplers the legs push the platform
#   almost vertically and the horizontal stiffness collapses (0.45 m couplers at 74 deg gave
#   1.3 mm/N along x, these give 0.055 mm/N);
# - legs 2 and 4 are mirror images of legs 1 and 3 (platform axes symmetric about both base
#   diagonals, symmetry group C2v). Four identical legs in 4-fold symmetry (C4, a "pinwheel":
#   arrangement="pinwheel", the non-shipped variant schoenflies_3t1r_pinwheel) are singular at
#   every pose on the central axis (x = y = 0, any z and rz, so at home), whatever the platform
#   offset: with its actuator locked a leg transmits one wrench within the 3T1R space (a force
#   on a line meeting the swivel and platform axes; its constraint couple about the radial axis
#   has no fz and no mz). A rotation about z keeps fz and the moment mz about the central axis,
#   so the four legs' wrenches have the same (fz, mz) and span one direction of that plane: the
#   screw about the central axis with vz fz + wz mz = 0 (pitch -mz/fz; pure rz when the distal
#   links point at the centre) is free. In group terms the four actuators carry the regular
#   representation A + B + E of C4, the 3T1R twists E (x, y) + 2 A (z, rz): one A is missing.
#   The mirror flips mz of legs 2 and 4 and keeps fz, so the (fz, mz) plane is spanned (C2v:
#   actuators A1 + A2 + B1 + B2 = twists vz + wz + (vx + vy) + (vx - vy)) and the locked robot
#   is rigid; the price is that C2v has only 1-D representations (no degenerate frequencies).
S3 = dict(
    base_side=0.90,  # square base plate, side (ground)
    R_base=0.40,  # actuated pivots A_i at R_base r_i, z = 0
    L_prox=0.35,  # proximal link (actuated arm), pivot A_i to elbow B_i
    prox=(Tube(0.040, 0.003), "steel"),  # tube D x t, material
    s_pi=0.08,  # Pi joint: hinge spacing on the input link I and the output link O
    L_coupler=0.50,  # Pi joint: coupler length (hinge to hinge)
    coupler=(Tube(0.025, 0.002), "aluminium"),
    pi_block=(0.03, 0.05, 0.10),  # I block: radial x along the hinge axes x along s (m)
    h_swivel=0.03,  # O: vertical swivel this far below O's lower Pi hinge
    L_dist=0.35,  # distal link, swivel axis on O to platform axis (horizontal)
    dist=(Tube(0.040, 0.003), "aluminium"),
    p_plat=(0.06, 0.10),  # platform axis of leg 1 in the platform frame (radial, tangential)
    plat=(0.28, 0.12, 0.012, "aluminium"),  # plate along the x = y diagonal: length, width, thick
    plat_c4=(0.22, 0.22, 0.012, "aluminium"),  # pinwheel variant: square plate (4-fold inertia)
    z_home=-0.50,  # platform (tcp) height at home
    gamma0=PI / 3,  # coupler inclination below the horizontal at q = 0 (zero configuration)
)


def s3_home(d: dict) -> dict:
    """Analytic home of a Schoenflies leg in its leg plane (refined by Gauss-Newton).

    The swivel point S_i lies on the leg plane, the distal link is horizontal from S_i to the
    platform axis P_i; the elbow B is the outer solution of |B - A| = L_prox and
    |top - (B + s/2 z)| = L_coupler, top being O's upper Pi hinge.

    Returns:
        ``sx`` radial coordinate of the swivel axis (m), ``alpha`` arm angle below the
        horizontal (rad), ``gamma`` coupler inclination below the horizontal, inward (rad).
    """
    s, h, L3 = d["s_pi"], d["h_swivel"], d["L_dist"]
    px, py = d["p_plat"]
    ty = py / L3
    sx = px + L3 * math.sqrt(1 - ty**2)
    top = np.array([sx, d["z_home"] + h + s])
    B = elbow(np.array([d["R_base"], 0.0]), d["L_prox"], top - [0, s / 2], d["L_coupler"])
    cvec = top - (B + [0, s / 2])
    return dict(
        sx=sx, alpha=math.atan2(-B[1], B[0] - d["R_base"]), gamma=math.atan2(-cvec[1], -cvec[0])
    )


def s3_sign(i: int, c4: bool) -> float:
    """+1, or -1 for the mirrored legs 2 and 4 of the C2v arrangement."""
    return 1.0 if i % 2 or c4 else -1.0


def s3_theta(i: int, d: dict, home: dict, c4: bool) -> float:
    """Home angle (rad) of leg i's distal link, direction (-cos th, -sin th) = (P - S)/L3."""
    px, py = d["p_plat"]
    return math.atan2(-s3_sign(i, c4) * py, home["sx"] - px)


def s3_arm(n: str, i: int, psi: float, d: dict, alpha: float) -> Parts:
    """Leg i's actuated revolute, proximal tube and passive elbow to the Pi input link I.

    Args:
        n: Leg name ("leg1"...).
        i: Leg number (1..4).
        psi: Leg angle about z (rad).
        d: Dimensions (``S3``).
        alpha: Home arm angle below the horizontal (rad).
    """
    sec, mat = d["prox"]
    return Parts(
        [tube(f"{n}_proximal", d["L_prox"], sec, mat, toml=("material", "section"))],
        [
            Joint(
                f"{n}_actuated",
                "revolute",
                "base",
                f"{n}_proximal",
                clean(Rz(psi) @ [d["R_base"], 0, 0]),
                (0.0, 0.0, psi),
                (0, 1, 0),
                200.0,
                10.0,
                doc=f"{n} at psi = {math.degrees(psi):g} deg: actuated revolute, axis tangent "
                f"e_{i} (leg frame y); q > 0 lowers the arm",
            ),
            Joint(
                f"{n}_elbow",
                "revolute",
                f"{n}_proximal",
                f"{n}_pi_in",
                (d["L_prox"], 0, 0),
                (0, 0, 0),
                (0, 1, 0),
                doc=f"{n}: passive revolute // e_{i} between the arm and the Pi input link I",
            ),
        ],
        guesses={f"{n}_actuated": alpha, f"{n}_elbow": -alpha},
    )


def s3_pi_links(n: str, d: dict) -> list[Link]:
    """The Pi joint's rigid blocks I and O and its two flexible couplers (in file order)."""
    s, h = d["s_pi"], d["h_swivel"]
    a, b, c = d["pi_block"]
    o_h = s + h + 0.02  # O block height: 10 mm above the upper hinge to 10 mm below the swivel
    sec, mat = d["coupler"]
    return [
        box(
            f"{n}_pi_in",
            (a, b, c),
            (0, 0, 0),
            "aluminium",
            doc=lambda m: (
                f"Pi input link I: hinges at z = +-{s / 2!r} m, elbow at its centre; "
                f"aluminium block 30 x 50 x 100 mm, m = {m:.4f} kg"
            ),
        ),
        tube(f"{n}_coupler_top", d["L_coupler"], sec, mat),
        tube(f"{n}_coupler_bottom", d["L_coupler"], sec, mat),
        box(
            f"{n}_pi_out",
            (a, b, o_h),
            (0, 0, 0.01 - o_h / 2),
            "aluminium",
            doc=lambda m: (
                f"Pi output link O: upper hinge at its origin, lower hinge at z = "
                f"-{s!r}, swivel at z = -{s + h!r}; aluminium block 30 x 50 x "
                f"{o_h * 1e3:g} mm, m = {m:.4f} kg"
            ),
        ),
    ]


def s3_parallelogram(n: str, i: int, d: dict, gamma: float) -> Parts:
    """Leg i's Pi joint: I, two couplers and O, the lower coupler closing on O (loop joint).

    Args:
        n: Leg name.
        i: Leg number.
        d: Dimensions (``S3``).
        gamma: Home coupler inclination below the horizontal (rad).
    """
    s, L2 = d["s_pi"], d["L_coupler"]
    Rc = Rz(PI) @ Ry(d["gamma0"])  # coupler frame in the Pi input frame at q = 0
    joints = [
        Joint(
            f"{n}_pi_in_top",
            "revolute",
            f"{n}_pi_in",
            f"{n}_coupler_top",
            (0, 0, s / 2),
            rpy_of(Rc),
            (0, 1, 0),
            doc=f"{n}: Pi hinge I-upper coupler (axis // e_{i})",
        ),
        Joint(
            f"{n}_pi_in_bottom",
            "revolute",
            f"{n}_pi_in",
            f"{n}_coupler_bottom",
            (0, 0, -s / 2),
            rpy_of(Rc),
            (0, 1, 0),
            doc=f"{n}: Pi hinge I-lower coupler (axis // e_{i})",
        ),
        Joint(
            f"{n}_pi_out_top",
            "revolute",
            f"{n}_coupler_top",
            f"{n}_pi_out",
            (L2, 0, 0),
            rpy_of(Rc.T),
            (0, 1, 0),
            doc=f"{n}: Pi hinge upper coupler-O (axis // e_{i})",
        ),
    ]
    loop = Loop(
        f"{n}_pi_out_bottom",
        "revolute",
        f"{n}_coupler_bottom",
        (L2, 0, 0),
        rpy_of(Rc.T),
        f"{n}_pi_out",
        (0, 0, -s),
        (0, 0, 0),
        (0, 1, 0),
        doc=f"{n}: Pi hinge lower coupler-O, closing the parallelogram (axis // e_{i})",
    )
    swing = gamma - d["gamma0"]
    return Parts(
        s3_pi_links(n, d),
        joints,
        [loop],
        {f"{n}_{k}": swing for k in ("pi_in_top", "pi_in_bottom", "pi_out_top")},
    )


def s3_distal(n: str, i: int, psi: float, d: dict, sg: float, theta: float) -> Parts:
    """Leg i's swivel, distal tube and vertical revolute to the platform (a tree joint for
    leg 1, a loop joint for the others).

    Args:
        n: Leg name.
        i: Leg number.
        psi: Leg angle about z (rad).
        d: Dimensions (``S3``).
        sg: +1, or -1 for a mirrored leg.
        theta: Home swivel angle (rad).
    """
    s, h, L3 = d["s_pi"], d["h_swivel"], d["L_dist"]
    px, py = d["p_plat"]
    sec, mat = d["dist"]
    parts = Parts(
        [tube(f"{n}_distal", L3, sec, mat, toml=("material", "section"))],
        [
            Joint(
                f"{n}_swivel",
                "revolute",
                f"{n}_pi_out",
                f"{n}_distal",
                (0, 0, -(s + h)),
                (0, 0, PI),
                (0, 0, 1),
                doc=f"{n}: vertical revolute O-distal link",
            )
        ],
        guesses={f"{n}_swivel": theta},
    )
    if i == 1:
        parts.joints.append(
            Joint(
                "leg1_platform",
                "revolute",
                "leg1_distal",
                "platform",
                (L3, 0, 0),
                (0, 0, PI),
                (0, 0, 1),
                doc="leg1: vertical revolute distal link-platform (the tree "
                "reaches the platform through leg 1)",
            )
        )
        parts.guesses["leg1_platform"] = -theta
    else:
        P = Rz(psi) @ [px, sg * py, 0] - np.array([px, py, 0])  # leg i's axis, platform frame
        parts.loops.append(
            Loop(
                f"{n}_platform",
                "revolute",
                f"{n}_distal",
                (L3, 0, 0),
                (0, 0, PI),
                "platform",
                clean(P),
                (0, 0, psi),
                (0, 0, 1),
                doc=f"{n}: vertical revolute distal link-platform, closing leg {i} on the platform",
            )
        )
    return parts


def s3_leg(i: int, d: dict, home: dict, c4: bool) -> Parts:
    """Leg i (1..4) at psi = (i-1) 90 deg: arm, Pi joint, distal link (see :func:`s3_arm`)."""
    psi = (i - 1) * PI / 2
    n = f"leg{i}"
    return Parts().add(
        s3_arm(n, i, psi, d, home["alpha"]),
        s3_parallelogram(n, i, d, home["gamma"]),
        s3_distal(n, i, psi, d, s3_sign(i, c4), s3_theta(i, d, home, c4)),
    )
