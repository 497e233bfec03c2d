"""The elastic model and its modes as plain arrays, for other FE or control tools.

:func:`model_arrays` gives what another tool needs to reuse the model at one pose:

* ``K``, ``M`` (n, n): stiffness (N/m, N m/rad, ...) and mass (kg, kg m, kg m^2) in the
  model's independent coordinates ``y`` (SI units, each coordinate a translation in m or a
  rotation in rad);
* ``labels`` (n,): the name of each coordinate (``node 3 (forearm_link) uz``,
  ``joint elbow_joint theta[0]``);
* ``coordinate_dofs`` (n,): the raw DOF of each coordinate (``6 node + axis`` for a nodal
  component, above ``6 n_nodes`` for a joint coordinate);
* ``nodes`` (n_nodes, 3): node positions (m, world axes);
* ``expand`` (6 n_nodes, n): the map from ``y`` to the nodal displacements
  ``[ux uy uz rx ry rz]`` of every node, node after node (m, rad; the condensed and
  constrained nodes included), ``expand @ phi`` is a mode at the nodes;
* ``elements`` (n_el, 2): node pairs of the beam elements; ``q``: the configuration.

:func:`save_model` writes them to ``.npz`` (numpy) or Matrix Market ``.mtx`` files (scipy,
one file per matrix, the labels in a text file beside); :func:`save_modes` writes modes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.io as sio
import scipy.sparse as sp

from pkm_pin.errors import OptionError
from pkm_pin.files import atomic_write, atomic_write_all
from pkm_pin.linalg.decisions import dense

#: file types :func:`save_model` writes
MODEL_SUFFIXES = (".npz", ".mtx")


def coordinate_labels(model) -> list[str]:
    """Names of the model's independent coordinates ``y`` (the kept ``z`` labels)."""
    z = model.labels()
    return [z[int(i)] for i in model.condensation.keep]


def expand_matrix(model) -> np.ndarray:
    """(6 n_nodes, n) map from the coordinates ``y`` to the nodal displacements (m, rad)."""
    X = np.asarray(model.expand(np.eye(model.n_dofs)))
    return X[: 6 * model.layout.n_nodes]


def model_arrays(model) -> dict[str, np.ndarray]:
    """The arrays of a model (module doc): ``K``, ``M``, ``labels``, ``coordinate_dofs``,
    ``nodes``, ``expand``, ``elements``, ``q``."""
    return {
        "K": dense(model.K).astype(float),
        "M": dense(model.M).astype(float),
        "labels": np.array(coordinate_labels(model), dtype=str),
        "coordinate_dofs": np.asarray(model.coordinate_dofs, int),
        "nodes": np.asarray(model.structure.nodes, float),
        "expand": expand_matrix(model),
        "elements": np.asarray(model.layout.elements, int).reshape(-1, 2),
        "q": np.asarray(model.q, float),
    }


def side_path(path: Path, name: str, suffix: str) -> Path:
    """``model.mtx`` -> ``model_<name><suffix>`` in the same folder."""
    return path.with_name(f"{path.stem}_{name}{suffix}")


def save_model(model, path) -> list[Path]:
    """Write the arrays of :func:`model_arrays`.

    Args:
        model: an :class:`~pkm_pin.elastic.model.ElasticModel`.
        path: ``.npz`` (one numpy archive, loads with ``np.load`` without pickle) or ``.mtx``
            (Matrix Market: ``<stem>_K.mtx``, ``<stem>_M.mtx``, ``<stem>_expand.mtx`` and
            ``<stem>_labels.txt``, ``<stem>_nodes.txt`` (x y z in m, one node a line)).

    Returns:
        The files written.

    Raises:
        OptionError: For another file type.
    """
    path = Path(path)
    arrays = model_arrays(model)
    suffix = path.suffix.lower()
    if suffix == ".npz":
        atomic_write(path, lambda p: np.savez(p, **arrays))
        return [path]
    if suffix != ".mtx":
        raise OptionError(f"export file {str(path)!r}: must end in {' or '.join(MODEL_SUFFIXES)}")
    items = []
    for name, comment in (
        ("K", "stiffness in the independent coordinates (SI)"),
        ("M", "mass in the independent coordinates (SI)"),
        ("expand", "coordinates -> nodal [ux uy uz rx ry rz] (m, rad), node after node"),
    ):
        data = sp.coo_matrix(arrays[name]) if name == "expand" else arrays[name]
        items.append(
            (
                side_path(path, name, ".mtx"),
                lambda f, data=data, comment=comment: sio.mmwrite(f, data, comment=comment),
            )
        )
    labels = "\n".join(arrays["labels"]) + "\n"
    items.append((side_path(path, "labels", ".txt"), lambda f: f.write_text(labels)))
    nodes = arrays["nodes"]
    header = "node positions x y z (m, world)"
    items.append((side_path(path, "nodes", ".txt"), lambda f: np.savetxt(f, nodes, header=header)))
    return atomic_write_all(items)


def modes_arrays(modes, quantities=None) -> dict[str, np.ndarray]:
    """Arrays of modes: ``frequencies_hz``, ``eigenvalues`` (rad^2/s^2), ``shapes`` (n, k)
    M-normalised in the coordinates, ``nodal`` (k, n_nodes, 6), ``labels``, ``nodes`` (m),
    ``elements``, ``n_zero``; with ``quantities`` (a
    :class:`~pkm_pin.analysis.modal_quantities.ModalQuantities`) also ``participation``,
    ``effective_mass`` (k, 6) and ``rigid_mass`` (6,)."""
    model = modes.model
    out = {
        "frequencies_hz": np.asarray(modes.frequencies_hz),
        "eigenvalues": np.asarray(modes.eigenvalues),
        "shapes": np.asarray(modes.shapes),
        "nodal": np.asarray(modes.nodal),
        "labels": np.array(coordinate_labels(model), dtype=str),
        "nodes": np.asarray(model.structure.nodes, float),
        "elements": np.asarray(model.layout.elements, int).reshape(-1, 2),
        "n_zero": np.array(int(modes.n_zero)),
    }
    if quantities is not None:
        out.update(
            participation=quantities.participation,
            effective_mass=quantities.effective_mass,
            rigid_mass=quantities.rigid_mass,
        )
    return out


def save_modes(modes, path, quantities=None) -> Path:
    """Write :func:`modes_arrays` to a ``.npz`` archive (``np.load`` without pickle)."""
    path = Path(path)
    if path.suffix.lower() != ".npz":
        raise OptionError(f"modes file {str(path)!r}: must end in .npz")
    arrays = modes_arrays(modes, quantities)
    atomic_write(path, lambda p: np.savez(p, **arrays))
    return path
