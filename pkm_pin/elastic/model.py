"""The elastic model at a pose: ``M q'' + K q = f`` in independent coordinates (seed eq. 50).

:func:`build_model` runs the per-pose pipeline on a :class:`~pkm_pin.elastic.layout.Layout`:
placement (pinocchio FK), element matrices, assembly, constraint elimination ``x = T z`` and
optional condensation ``z = T_s y``, as its :class:`~pkm_pin.elastic.model_options.ModelOptions`
choose. The result keeps every map needed to bring a solution back to every node (condensed
ones included) and to any frame of the robot, and the options it was built with.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from pkm_pin._blas import limited_blas
from pkm_pin.deprecation import warn_deprecated
from pkm_pin.elastic.assembly import DENSE_ASSEMBLY, raw_matrices
from pkm_pin.elastic.condensation import Condensation, condense, condense_sparse
from pkm_pin.elastic.elimination import Elimination, eliminate
from pkm_pin.elastic.layout import Layout
from pkm_pin.elastic.model_options import ModelOptions, resolve_model_options
from pkm_pin.elastic.structure import Structure, place
from pkm_pin.errors import KinematicsError, SpecError
from pkm_pin.geometry import G
from pkm_pin.kinematics.closure import CLOSURE_ROWS
from pkm_pin.kinematics.residuals import closure_residual

_AXES = ("ux", "uy", "uz", "rx", "ry", "rz")


@dataclass(frozen=True)
class ElasticModel:
    """Stiffness and mass of the robot at one pose, in the independent coordinates ``y``.

    Attributes:
        structure: the placed structure (geometry at q).
        elimination: the constraint elimination ``x_raw = T z``.
        condensation: the condensation ``z = T_s y`` (the map; the choice that made it is
            ``options.condensation``).
        K: (n, n) symmetric positive semi-definite stiffness (SI units): a dense array up to
            :data:`~pkm_pin.elastic.assembly.DENSE_ASSEMBLY` raw DOFs, a scipy CSC matrix
            above (``pkm_pin.linalg.decisions.dense`` gives an array either way).
        M: (n, n) symmetric positive definite mass, dense or CSC like ``K``.
        options: the :class:`~pkm_pin.elastic.model_options.ModelOptions` it was built with
            (beam mass model, condensation).
    """

    structure: Structure
    elimination: Elimination
    condensation: Condensation
    K: np.ndarray
    M: np.ndarray
    options: ModelOptions

    @property
    def mass(self) -> str:
        """The beam mass model used (``options.mass``: ``consistent`` or ``lumped``)."""
        return self.options.mass

    @property
    def method(self) -> str:
        """Deprecated: the condensation used, ``options.condensation``."""
        warn_deprecated("ElasticModel.method", "ElasticModel.options.condensation")
        return self.options.condensation

    @property
    def layout(self) -> Layout:
        return self.structure.layout

    @property
    def n_dofs(self) -> int:
        return self.K.shape[0]

    def require_dofs(self, consequence: str) -> int:
        """:attr:`n_dofs`, if there is any.

        Raises:
            SpecError: No degree of freedom (every link rigid and every joint locked, or
                everything clamped), saying the ``consequence`` for the analysis asked for.
        """
        if self.K.shape[0] == 0:
            raise SpecError(
                "the model has no degrees of freedom (every link rigid and every joint locked, "
                f"or everything clamped): {consequence}; make a link flexible or a joint elastic"
            )
        return self.K.shape[0]

    @property
    def q(self) -> np.ndarray:
        return self.structure.q

    def expand(self, y):
        """Raw DOFs ``x = T T_s y`` of (n,) or (n, k) independent coordinates."""
        return self.elimination.apply(self.condensation.apply(y))

    @property
    def coordinate_dofs(self) -> np.ndarray:
        """(n,) raw DOF of each independent coordinate ``y`` (each is one raw DOF: a nodal
        component of a master node, or a joint coordinate)."""
        el = self.elimination
        raw_of_z = np.empty(el.n, dtype=int)
        ok = el.z_of_raw >= 0
        raw_of_z[el.z_of_raw[ok]] = np.flatnonzero(ok)
        return raw_of_z[self.condensation.keep]

    def node_displacements(self, x_raw):
        """(n_nodes, 6) ``[ux uy uz rx ry rz]`` of every node (m, rad) from raw DOFs."""
        return np.asarray(x_raw)[: 6 * self.layout.n_nodes].reshape(-1, 6)

    def frame_offset(self, frame: str) -> tuple[int, np.ndarray]:
        """(node, ``G(P - x_node)``) of a frame: the node it rides on and the rigid offset map
        that carries that node's ``[u; r]`` to the frame's origin ``P``.

        Args:
            frame: any pinocchio frame name of the robot (an unknown one lists the names).
        """
        lay, st = self.layout, self.structure
        lay.robot.frame_id(frame)  # clear error for unknown names
        node, _ = lay.frames[frame]
        return node, G(st.frame_point(frame) - st.nodes[node])

    def frame_map(self, frame: str) -> sp.csr_matrix:
        """(6, n_raw) map from raw DOFs to the displacement ``[u; r]`` of a frame's origin.

        Args:
            frame: any pinocchio frame name of the robot.
        """
        node, Gf = self.frame_offset(frame)
        cols = 6 * node + np.arange(6)
        return sp.csr_matrix(
            (Gf.ravel(), (np.repeat(np.arange(6), 6), np.tile(cols, 6))),
            shape=(6, self.layout.n_raw),
        )

    def frame_displacement(self, frame: str, x_raw) -> np.ndarray:
        """Displacement ``[u; r]`` (6,) of a frame's origin from raw DOFs (n_raw,): the
        frame's node carried by ``G(P - x_node)`` (same as ``frame_map(frame) @ x_raw``)."""
        node, Gf = self.frame_offset(frame)
        return Gf @ np.asarray(x_raw)[6 * node : 6 * node + 6]

    def moving_joints(self, shapes, rtol: float = 0.1) -> list[str]:
        """Names of the joints whose coordinates move in the given shapes (n, k) of ``y``: the
        joints that leave a mechanism free (those within ``rtol`` of the largest motion)."""
        X = np.atleast_2d(np.asarray(self.expand(shapes)).T).T
        motion = {
            c.name: float(np.linalg.norm(X[c.theta])) for c in self.layout.connections if c.ndof
        }
        top = max(motion.values(), default=0.0)
        return [n for n, v in motion.items() if top > 0 and v >= rtol * top]

    def labels(self) -> list[str]:
        """Names of the independent coordinates ``z`` (before condensation)."""
        return z_labels(self.layout, self.elimination)


def z_labels(layout: Layout, elim: Elimination) -> list[str]:
    """Names of the independent coordinates ``z``: ``node k (body) ux`` or ``joint J theta[i]``."""
    out = [""] * elim.n
    for k in range(layout.n_nodes):
        for a in range(6):
            col = elim.z_of_raw[6 * k + a]
            if col >= 0:
                out[col] = f"node {k} ({layout.bodies[layout.node_body[k]].name}) {_AXES[a]}"
    for c in layout.connections:
        for i, d in enumerate(c.theta):
            col = elim.z_of_raw[d]
            if col >= 0:
                out[col] = f"joint {c.name} theta[{i}]"
    return out


def condensed_coordinates(st: Structure, elim: Elimination) -> np.ndarray:
    """Columns of ``z`` that the seed's cases a), b), c) condense (cammarata).

    Joint coordinates of non-locked joints with a flexible side, and the joint node of
    beam-beam joints: raw DOFs decided once per layout, mapped to this pose's ``z`` (a raw
    DOF that the loop closure made a slave has no column and is left out).
    """
    raw = st.layout.plans.once("condensed", lambda: _condensed_raw(st.layout))
    out = elim.z_of_raw[raw]
    return out[out >= 0]


def _condensed_raw(lay) -> np.ndarray:
    kinds = [b.kind for b in lay.bodies]
    out = []
    for c in lay.connections:
        if c.ndof == 0:
            continue
        ka, kb = kinds[lay.node_body[c.node_a]], kinds[lay.node_body[c.node_b]]
        if "flexible" not in (ka, kb):
            continue
        out.extend(c.theta)
        if c.condense_node >= 0:
            out.extend(6 * c.condense_node + np.arange(6))
    out = np.asarray(out, dtype=int)
    out.setflags(write=False)
    return out


class _ZLabels:
    """Names of the z coordinates, built only when an error message needs one."""

    def __init__(self, st, el):
        self.st, self.el = st, el

    def __getitem__(self, i):
        return z_labels(self.st.layout, self.el)[i]


def assemble(
    st: Structure,
    options: ModelOptions | None = None,
    *,
    mass: str | None = None,
    condensation: str | None = None,
) -> ElasticModel:
    """Matrices of the placed structure (see :func:`build_model`, the same options)."""
    options = resolve_model_options(
        options, mass=mass, condensation=condensation, argument="options"
    )
    el = eliminate(st)
    condensed = options.condensation == "cammarata"
    cond = condensed_coordinates(st, el) if condensed else np.zeros(0, int)
    if st.layout.n_raw <= DENSE_ASSEMBLY:  # assembled straight into the elimination's numbering
        Kr, Mr = raw_matrices(st, options.mass, el.order, dense=True)
        Kz, Mz = el.project_ordered(Kr), el.project_ordered(Mr)
        K, M, c = condense(Kz, Mz, cond, _ZLabels(st, el))
    else:  # sparse from assembly to eigensolve, projected and condensed in one
        Kr, Mr = raw_matrices(st, options.mass, dense=False)
        K, M, c = condense_sparse(el.T, Kr, Mr, cond, _ZLabels(st, el))
    return ElasticModel(st, el, c, K, M, options)


@limited_blas
def build_model(
    layout: Layout,
    q=None,
    *,
    options: ModelOptions | None = None,
    mass: str | None = None,
    condensation: str | None = None,
    data=None,
    check_closure: bool = True,
) -> ElasticModel:
    """Build the elastic model of a layout at configuration ``q``.

    Args:
        layout: topology from :func:`~pkm_pin.elastic.layout.build_layout`.
        q: configuration (pinocchio ``nq`` vector); default the robot's reference posture.
        options: the :class:`~pkm_pin.elastic.model_options.ModelOptions` (beam mass model,
            condensation); default ``ModelOptions()`` (consistent mass, cammarata).
        mass, condensation: shorthand for ``options=ModelOptions(mass=..., condensation=...)``
            (``"consistent"`` or ``"lumped"``; ``"cammarata"`` or ``"none"``); not with
            ``options``.
        data: optional pinocchio Data (default: this thread's, kept with the layout).
        check_closure: refuse a ``q`` at which the robot's loops are open (False: ``q`` is
            known closed, e.g. by the IKP that returned it with its residual; saves a frame
            placement pass, ~0.1 ms a 3T1R map cell).

    Returns:
        The :class:`ElasticModel`.

    Raises:
        KinematicsError: A loop of the layout is open at ``q`` by more than
            :data:`CLOSURE_TOL` (the message names the loop joint and its residual); not
            checked with ``check_closure=False``.
        OptionError: A choice out of its list, or ``options`` and a keyword both given.
    """
    options = resolve_model_options(
        options, mass=mass, condensation=condensation, argument="options"
    )
    if data is None:  # one pinocchio Data per layout and thread, reused pose after pose
        data = layout.plans.data(layout.robot.model)
    st = place(layout, q, data)
    if check_closure:
        check_closed(layout, st.q)
    return assemble(st, options)


#: largest loop-closure residual (m or rad) at which a configuration counts as closed
CLOSURE_TOL = 1e-7


def check_closed(layout: Layout, q) -> None:
    """Refuse a configuration at which a loop joint of the layout is open.

    Raises:
        KinematicsError: Naming the worst loop joint, its residual and what to do.
    """
    robot = layout.robot
    own = tuple(getattr(robot, "loops", ()))
    if not own or own != tuple(layout_loops(layout)):
        return  # loops passed to build_layout in Python: their closure is the caller's
    r = np.abs(closure_residual(robot, q))
    sizes = [CLOSURE_ROWS[lj.type] for lj in robot.loops]
    worst = [float(part.max()) for part in np.split(r, np.cumsum(sizes)[:-1])]
    i = int(np.argmax(worst))
    if worst[i] > CLOSURE_TOL:
        raise KinematicsError(
            f"the loops are open at this q: loop joint {robot.loops[i].name!r} misses by "
            f"{worst[i]:.3e} (m or rad, > {CLOSURE_TOL:g}); close them first with the IKP "
            "(pkm-pin ik, pkm_pin.solve_ik) or the DK (pkm_pin.solve_dk)"
        )


def layout_loops(layout: Layout) -> list:
    """The loop joints the layout closes (the robot's own unless build_layout got others)."""
    names = [c.name for c in layout.connections if c.kind == "loop"]
    own = {lj.name: lj for lj in getattr(layout.robot, "loops", ())}
    return [own[n] for n in names if n in own]
