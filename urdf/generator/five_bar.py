"""The planar five-bar ``five_bar`` (2 dof): dimensions ``F5``, arms and tip loop joint."""

from __future__ import annotations

import math

import numpy as np

from pkm_pin.spec import Tube

from .linalg import PI, elbow
from .model import Joint, Link, Loop, Mechanism, Parts
from .solids import box, mm, tube

F5 = dict(
    a=0.10,  # base pivots at (+-a, 0, 0)
    L_prox=0.20,  # proximal links
    L_dist=0.30,  # distal links
    tube_prox=(Tube(0.025, 0.002), "aluminium"),
    tube_dist=(Tube(0.020, 0.002), "aluminium"),
    home=(0.0, 0.30),  # tip (tcp) at home
    offset=(0.05, 0.33),
)

# --check: straight task paths from home to these corners (x, y (m))
F5_WORKSPACE = [(x, y) for x in (-0.15, 0.15) for y in (0.2, 0.4)]


def f5_arm(side: str, sx: float, d: dict) -> Parts:
    """One arm of the five-bar: actuated base revolute, proximal tube, elbow, distal tube.

    Args:
        side: "left" or "right".
        sx: -1 (left) or +1 (right): side of the base pivot and of the elbow (outward).
        d: Dimensions (``F5``).
    """
    a, L1, L2 = d["a"], d["L_prox"], d["L_dist"]
    A, T = np.array([sx * a, 0.0]), np.array(d["home"])
    E = elbow(A, L1, T, L2, side=-sx)  # elbows outward (left elbow to the left)
    th1 = math.atan2(E[1] - A[1], E[0] - A[0])
    th2 = math.atan2(T[1] - E[1], T[0] - E[0]) - th1
    (sp, mp), (sd, md) = d["tube_prox"], d["tube_dist"]
    return Parts(
        [
            tube(f"{side}_proximal", L1, sp, mp),
            tube(f"{side}_distal", L2, sd, md, toml=("section",)),
        ],
        [
            Joint(
                f"{side}_base",
                "revolute",
                "base",
                f"{side}_proximal",
                (sx * a, 0, 0),
                (0, 0, 0),
                (0, 0, 1),
                50.0,
                10.0,
                doc=f"{side} actuated base revolute, axis z, at x = {sx * a:+g} m",
            ),
            Joint(
                f"{side}_elbow",
                "revolute",
                f"{side}_proximal",
                f"{side}_distal",
                (L1, 0, 0),
                (0, 0, 0),
                (0, 0, 1),
                doc=f"{side} passive elbow",
            ),
        ],
        guesses={f"{side}_base": th1, f"{side}_elbow": (th2 + PI) % (2 * PI) - PI},
    )


def five_bar() -> Mechanism:
    """The planar five-bar (2 dof): two arms closed by the tip revolute (a loop joint)."""
    d = F5
    a, L1, L2 = d["a"], d["L_prox"], d["L_dist"]
    base = box(
        "base",
        (0.40, 0.08, 0.02),
        (0, 0, -0.03),
        "aluminium",
        role="ground",
        doc="base bar 0.40 x 0.08 x 0.02 m under the pivots (the clamped ground)",
    )
    parts = Parts([base]).add(f5_arm("left", -1.0, d), f5_arm("right", 1.0, d))
    parts.links.append(Link("tcp", doc="massless task frame at the tip axis"))
    parts.joints.append(Joint("tcp_joint", "fixed", "left_distal", "tcp", (L2, 0, 0), (0, 0, 0)))
    parts.loops.append(
        Loop(
            "tip_joint",
            "revolute",
            "left_distal",
            (L2, 0, 0),
            (0, 0, 0),
            "right_distal",
            (L2, 0, 0),
            (0, 0, 0),
            (0, 0, 1),
            doc="tip revolute closing the two arms (loop joint)",
        )
    )
    (sp, mp), (sd, md) = d["tube_prox"], d["tube_dist"]
    doc = f"""
Planar five-bar (2 dof, x-y plane, all axes z): base pivots at (+-{a}, 0, 0) m (actuated),
proximal links {L1} m ({mp} tube {mm(sp)} mm),
distal links {L2} m ({md} tube {mm(sd)} mm), all flexible.
Tree: base -> left_base -> left_proximal -> left_elbow -> left_distal (-> tcp) and
      base -> right_base -> right_proximal -> right_elbow -> right_distal;
the tip revolute tip_joint (loop joint) joins the two distal ends. Working mode: elbows outward.
Home: tip at {d["home"]} m; pose "offset": tip at {d["offset"]} m.
"""
    return Mechanism(
        "five_bar",
        doc,
        parts.links,
        parts.joints,
        parts.loops,
        ["left_base", "right_base"],
        "tcp",
        "x y",
        {"home": (d["home"], parts.guesses), "offset": (d["offset"], None)},
        dict(material=mp, section=sp, elements=4),
        "All four links are flexible aluminium tubes; the base bar is the ground.",
    )
