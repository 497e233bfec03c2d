#!/usr/bin/env python
"""Generate the shipped parallel kinematic machines (PKMs) of ``urdf/``.

    python urdf/make_pkms.py            # writes urdf/<stem>.urdf and urdf/<stem>.toml
    python urdf/make_pkms.py --out DIR  # the same files into DIR (used by the tests)
    python urdf/make_pkms.py --check    # also sample the workspace and print conditioning
    python urdf/make_pkms.py --variants --out DIR  # also the non-shipped variants (into DIR)

Every robot is an ordinary URDF whose joints form a spanning tree of the mechanism, plus the
``pkm:`` extension of ``urdf/README.md`` (loop joints, actuated joints, task frame, named poses)
and a TOML elastic specification beside it with the same stem. Dimensions below are the single
source of truth: the URDF inertias are computed from the same tube/box dimensions and
materials that the TOML gives to the elastic model (``mass = "material"``: beam mass
``rho A L``), so an outside FE model rebuilt from URDF + TOML sees the same robot.

Uses pinocchio, numpy and the package itself: materials from ``pkm_pin.spec.materials``,
sections (``Tube``, ``Circle``, ``Rectangle``) from ``pkm_pin.spec.sections``, the pinocchio
model with its loop frames and task from ``pkm_pin.robot.load_robot``, ``perpendicular`` from
``pkm_pin.geometry``; the written TOML is read back with ``pkm_pin.spec``, the written URDF
with ``load_robot`` (its poses closed by ``pkm_pin.kinematics``), and ``--check`` analyses
them with ``pkm_pin.kinematics``. The output is deterministic (no random numbers, numbers
written with ``repr`` so they read back bit for bit) and the shipped files are compared byte
for byte with it, which fixes three choices (see ``solve`` and the solid builders):

- the closed configurations of the named poses are solved here with a Gauss-Newton on
  pinocchio frame placements and Jacobians (loop residuals: 3 position rows + 2 axis-alignment
  rows per revolute, 3 rows per spherical; task residuals on the ``tcp`` frame), starting from
  an analytic guess, to |r| < 1e-13 (``pkm_pin.kinematics.solve_ik`` reaches the same
  configurations within ~1e-14 rad, with other last digits);
- all link inertias, and the tube and disc masses, use their closed forms (checked against
  ``prism_inertia``, the package's section properties, to 1e-12; written from those, some
  last digits would differ);
- ``nu`` of a material is written as the nominal value its preset was built from.

Units: m, kg, kg m^2, rad, Pa, kg/m^3. World frame: z up, the base plane is z = 0 and the
moving platform hangs below it.

Conventions used by all three robots
------------------------------------
- Every flexible link is a straight tube along its own +x axis, from its joint origin
  (0, 0, 0) to (L, 0, 0), where its child joint or its loop joint sits; URDF inertia of a thin
  walled tube is exact for the tube (``m = rho pi (D^2 - d^2)/4 L``, axial
  ``m (ro^2 + ri^2)/2``, transverse ``m (3 (ro^2 + ri^2) + L^2)/12`` about the centre).
- Rigid links (short Pi links, platforms, universal-joint crosses, ball housings) are solid
  boxes, cylinders or spheres of a named material; their URDF inertia is the solid's.
- Revolute axes are always +x, +y or +z of the joint frame (pinocchio RX/RY/RZ joints, nq = 1);
  joint limits are +-pi (pinocchio does not enforce them; they only keep nq = 1).
- ``q`` of a ``<pkm:pose>`` is in pinocchio's order, which is the order of the movable
  ``<joint>`` elements in the file (the generator writes them depth first, siblings sorted by
  joint name, which is the order ``pin.buildModelFromUrdf`` uses, and checks it).
- Loop joint frames: ``link_a`` / ``link_b`` origins in the link frames; at every closed
  configuration the two frames coincide up to the joint's own motion (a rotation about the
  axis for a revolute, any rotation for a spherical).
"""

from __future__ import annotations

import sys
from pathlib import Path

# The generator's modules are in urdf/generator/ (repository tooling, not in the wheel).
sys.path.insert(0, str(Path(__file__).resolve().parent))

from generator.driver import main  # noqa: E402

if __name__ == "__main__":
    main(description=__doc__.split("\n\n")[0])
