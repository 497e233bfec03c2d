"""The Schoenflies-motion (3T1R) machine ``schoenflies_3t1r`` and its non-shipped C4
variant ``schoenflies_3t1r_pinwheel``: base, platform, URDF comment and assembly of the
legs of ``schoenflies_legs``."""

from __future__ import annotations

import math

from .linalg import PI
from .model import Joint, Link, Mechanism, Parts
from .schoenflies_legs import S3, s3_home, s3_leg, s3_theta
from .solids import box, mm

# --check: straight task paths from home to these corners (x, y, z (m), rz (rad))
S3_WORKSPACE = [
    (x, y, z, c)
    for x in (-0.2, 0.2)
    for y in (-0.2, 0.2)
    for z in (-0.4, -0.6)
    for c in (-0.5, 0.5)
]


def s3_base(d: dict) -> Link:
    """The square base plate above the actuated pivots (the clamped ground)."""
    side = d["base_side"]
    return box(
        "base",
        (side, side, 0.03),
        (0, 0, 0.04),
        "aluminium",
        role="ground",
        doc=f"square aluminium base plate {side} x {side} x 0.03 m above the pivots "
        f"(the clamped ground)",
    )


def s3_platform(d: dict, c4: bool) -> Parts:
    """The moving platform plate (its frame on leg 1's platform axis) and the tcp frame at its
    centre; a square plate for the pinwheel variant."""
    px, py = d["p_plat"]
    pl, pw, tp, pm = d["plat_c4" if c4 else "plat"]
    how = "square, sides along x and y" if c4 else "along the x = y diagonal"
    plate = box(
        "platform",
        (pl, pw, tp),
        (-px, -py, 0),
        pm,
        yaw=0.0 if c4 else PI / 4,
        doc=lambda m: (
            f"moving platform: {pm} plate {pl * 1e3:g} x {pw * 1e3:g} x "
            f"{tp * 1e3:g} mm {how}, m = {m:.4f} kg; its frame is on leg 1's "
            f"platform axis, ({px!r}, {py!r}) m from the centre"
        ),
    )
    return Parts(
        [plate, Link("tcp", doc="massless task frame at the platform centre")],
        [Joint("tcp_joint", "fixed", "platform", "tcp", (-px, -py, 0), (0, 0, 0))],
    )


def s3_platform_doc(d: dict, c4: bool) -> tuple[str, str]:
    """(platform paragraph, variant paragraph) of the Schoenflies URDF comment."""
    px, py = d["p_plat"]
    pl, pw, tp, pm = d["plat_c4" if c4 else "plat"]
    if not c4:
        return (
            f"platform: axis of leg i at Rz(psi_i) ({px}, +-{py}) m from the centre, + for "
            f"legs 1 and 3,\n"
            f"      - for legs 2 and 4 (mirror images): the platform axes are ({px}, {py}), "
            f"({py}, {px}),\n"
            f"      (-{px}, -{py}), (-{py}, -{px}) m, symmetric about both diagonals of the "
            f"base; rigid\n"
            f"      {pm} plate {pl} x {pw} x {tp} m along the x = y diagonal; tcp at its "
            f"centre, mid plane"
        ), ""
    plat = (
        f"platform: axis of leg i at Rz(psi_i) ({px}, {py}) m from the centre (all four "
        f"legs alike,\n"
        f"      a pinwheel: the distal links are offset tangentially in the same sense); "
        f"rigid {pm}\n"
        f"      square plate {pl} x {pw} x {tp} m, sides along x and y; tcp at its centre, "
        f"mid plane"
    )
    sym = f"""
NOT SHIPPED (make_pkms.py option "variants"): the 4-fold (C4) variant of schoenflies_3t1r. It is
singular at every pose on the central axis (x = y = 0, any z and rz, so at home), for any
platform offset: locked, the four legs' wrenches have the same fz and mz, and the screw
about the central axis with vz fz + wz mz = 0 is free (its elastic model has one zero mode
there). Away from the axis it is regular; at home its spectrum has C4's degenerate pairs.
Poses: home, offset, and "axis" (tcp at (0, 0, {d["z_home"] + 0.05:g}) m, rz = 0.2), again on \
the axis."""
    return plat, sym


def s3_doc(d: dict, c4: bool, home: dict) -> str:
    """The URDF comment of the Schoenflies machine (architecture, dimensions, home)."""
    plat, sym = s3_platform_doc(d, c4)
    (prox, pm), (cpl, cm), (dist, dm) = d["prox"], d["coupler"], d["dist"]
    alpha = home["alpha"]
    arms = f"{math.degrees(abs(alpha)):.3f} deg {'below' if alpha > 0 else 'above'}"
    mirror = "" if c4 else " up to the mirror"
    zero = f"{math.degrees(d['gamma0']):g}"
    couplers = f"{math.degrees(home['gamma']):.3f}"
    distal = f"{math.degrees(abs(s3_theta(4, d, home, c4))):.3f}"
    return f"""
Schoenflies-motion (3T1R) PKM of the chapter's case study (seed section 7): four legs at
psi = 0, 90, 180, 270 deg on a square base; per leg

  base -R(e)- proximal -R(e)- I =Pi(e)= O -R(z)- distal -R(z)- platform
  (actuated)  (flexible)      (rigid, 2 flexible couplers)  (flexible)      (rigid)

e = tangent to the base circle (leg frame y). R(e) R(e) Pi(e) R(z) R(z): each leg's twist
system has rank 5 and exerts one constraint couple about its radial axis; legs at 0/180 and
90/270 together forbid rx and ry: the platform has 3 translations and rz.
Spanning tree: leg 1 reaches the platform; legs 2-4 close on it with revolute loop joints
leg{{2,3,4}}_platform. In each Pi the lower coupler is a child of I and closes on O with the
revolute loop joint leg{{i}}_pi_out_bottom.

Dimensions (the chapter publishes none; a plausible pick-and-place machine):
  base: square {d["base_side"]} m; actuated axes at {d["R_base"]} m from the centre, z = 0
  proximal: {d["L_prox"]} m, {pm} tube {mm(prox)} mm (flexible)
  Pi: hinge spacing {d["s_pi"]} m on I and O (rigid aluminium blocks), couplers {d["L_coupler"]} m,
      {cm} tube {mm(cpl)} mm (flexible)
  O: vertical swivel {d["h_swivel"]} m below the lower Pi hinge
  distal: {d["L_dist"]} m, {dm} tube {mm(dist)} mm (flexible), horizontal
  {plat}
Home: tcp at (0, 0, {d["z_home"]}) m, rz = 0, all legs alike{mirror} (arms
{arms} the horizontal, couplers {couplers} deg below the
horizontal, distal links {distal} deg off the inward radial direction).
Zero configuration q = 0: arms horizontal, I and O upright, couplers {zero} deg
below the horizontal, distal links pointing at the base axis, platform turned by 180 deg
relative to leg 1's distal link.{sym}
"""


def schoenflies(arrangement: str = "mirror") -> Mechanism:
    """The shipped 3T1R machine (``arrangement="mirror"``: legs 2 and 4 mirror images of legs 1
    and 3, C2v) or its non-shipped C4 variant (``"pinwheel"``: four identical legs turned by
    90 deg, square platform plate), which is singular on the whole central axis (see the notes
    above ``S3``); its elastic model has one zero mode there and degenerate pairs.

    Raises:
        ValueError: Unknown arrangement.
    """
    if arrangement not in ("mirror", "pinwheel"):
        raise ValueError(f"arrangement must be 'mirror' or 'pinwheel', got {arrangement!r}")
    c4 = arrangement == "pinwheel"
    d, zh = S3, S3["z_home"]
    home = s3_home(d)
    parts = Parts([s3_base(d)]).add(
        *(s3_leg(i, d, home, c4) for i in range(1, 5)), s3_platform(d, c4)
    )
    tdoc = """\
Flexible: proximal (steel), Pi couplers (aluminium, [defaults]), distal (aluminium) links.
Rigid: base (ground), Pi input/output links, platform. All joints passive except the four
actuated base revolutes (locked). Loop joints (leg*_pi_out_bottom, leg*_platform) are passive."""
    poses = {
        "home": ((0.0, 0.0, zh, 0.0), parts.guesses),
        "offset": ((0.05, -0.02, zh - 0.03, 0.3), None),
    }
    if c4:  # a second pose on the (singular) central axis
        poses["axis"] = ((0.0, 0.0, zh + 0.05, 0.2), None)
    return Mechanism(
        "schoenflies_3t1r_pinwheel" if c4 else "schoenflies_3t1r",
        s3_doc(d, c4, home),
        parts.links,
        parts.joints,
        parts.loops,
        [f"leg{i}_actuated" for i in range(1, 5)],
        "tcp",
        "x y z rz",
        poses,
        dict(material=d["coupler"][1], section=d["coupler"][0], elements=4),
        tdoc,
    )
