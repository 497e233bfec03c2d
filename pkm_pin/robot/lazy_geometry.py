"""Geometry on demand: a robot's visual and collision GeometryModels, built on first access.

``load_robot`` checks now that every mesh of the URDF can be found (:func:`geometry_models`)
and leaves the building (opening the meshes) to the first reader of ``Robot.visual_model`` /
``Robot.collision_model`` (:class:`GeometryField`), once and thread-safe: the elastic model
never reads the visual meshes, and only the embedded defaults read the collision geometry.
"""

from __future__ import annotations

import threading
from pathlib import Path

import pinocchio as pin

from pkm_pin.errors import RobotFileError
from pkm_pin.robot.registry import mesh_problem

__all__ = ["GeometryField", "LazyGeometry", "geometry_models", "geometry_state"]


class LazyGeometry:
    """One GeometryModel of a robot, built from its URDF on first use, once (thread-safe).

    It holds the model the geometry is built on (with its loop frames), the URDF path, the
    geometry type and the package dirs; pickling keeps the recipe, not the lock.
    """

    def __init__(self, model, path: Path, kind, dirs: tuple[str, ...]):
        self.recipe = (model, path, kind, dirs)
        self._lock = threading.Lock()
        self._built = None

    def __reduce__(self):
        return LazyGeometry, self.recipe

    def get(self):
        """The GeometryModel, built by the first caller (the others wait for it).

        Raises:
            RobotFileError: Pinocchio cannot read a mesh.
        """
        with self._lock:
            if self._built is None:
                model, path, kind, dirs = self.recipe
                try:
                    self._built = pin.buildGeomFromUrdf(
                        model, str(path), kind, package_dirs=list(dirs)
                    )
                except ValueError as exc:  # pinocchio: "Mesh package://... could not be found."
                    text = " ".join(str(exc).split())  # one line: the loader's may span several
                    raise RobotFileError(
                        f"URDF {path} (package folders {list(dirs)}): a mesh does not load: {text}"
                    ) from exc
            return self._built


class GeometryField:
    """``Robot.visual_model`` / ``Robot.collision_model``: a read-only dataclass field whose
    value may be a :class:`LazyGeometry`, resolved (and cached on the instance) on access."""

    ready = False  # True once the dataclass is made: until then the field has no default

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            if self.ready:
                return self
            raise AttributeError(self.name)
        value = obj.__dict__[self.name]
        if isinstance(value, LazyGeometry):
            value = obj.__dict__[self.name] = value.get()
        return value

    def __set__(self, obj, value) -> None:  # only the dataclass __init__ gets here (frozen)
        obj.__dict__[self.name] = value


def geometry_state(value) -> str:
    """``"on demand"``, ``"none"`` or ``"loaded"``: a geometry field's stored value, unread."""
    return "on demand" if isinstance(value, LazyGeometry) else "none" if value is None else "loaded"


def geometry_models(root, model, path: Path, dirs: tuple[str, ...]):
    """Load step 3: the visual and collision geometry of a URDF, each a :class:`LazyGeometry`
    on ``model`` (with its loop frames); every mesh must be found now.

    Args:
        root: The parsed URDF (its ``<mesh>`` elements).
        model: The pinocchio model the geometry is placed on.
        path: The URDF file.
        dirs: Folders that resolve ``package://`` URIs.

    Returns:
        ``(visual, collision)``.

    Raises:
        RobotFileError: A mesh that cannot be found (the message names it, the URDF and dirs).
    """
    bodies = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    problem = mesh_problem(root, dirs, bodies)
    if problem is not None:
        raise RobotFileError(f"{problem} (URDF {path}, package_dirs {list(dirs)})")
    visual = LazyGeometry(model, path, pin.GeometryType.VISUAL, dirs)
    collision = LazyGeometry(model, path, pin.GeometryType.COLLISION, dirs)
    return visual, collision
