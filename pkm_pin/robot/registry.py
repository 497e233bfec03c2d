"""Where robots come from: example-robot-data's files by name, the shipped robots, any path.

``pip install example-robot-data`` ships the data only; the names here are those of its
upstream Python loader (the table is :mod:`pkm_pin.robot.erd_table`; ``ur3`` loads the UR3
here, not the UR5 as upstream does). Every other URDF of the data loads by its path
(:func:`unnamed_erd_urdfs`). The shipped robots (the PKMs of the repository's ``urdf/``
folder) load by their file stem: from the source tree, or from ``pkm_pin/data/robots`` in an
installed wheel.
"""

from __future__ import annotations

import atexit
import contextlib
import importlib.metadata
import os
import shutil
import tempfile
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path

from pkm_pin.errors import OptionError, RobotFileError, UnknownNameError, UrdfError, require
from pkm_pin.files import input_problem
from pkm_pin.robot.erd_table import ERD_ROBOTS, RobotEntry
from pkm_pin.robot.xacro_sandbox import sandboxed

__all__ = [
    "ERD_ROBOTS",
    "RobotEntry",
    "available_robots",
    "erd_urdfs",
    "expand_xacro",
    "mesh_problem",
    "package_dirs",
    "resolve",
    "robots_dir",
    "shipped_dir",
    "shipped_robots",
    "unnamed_erd_urdfs",
]


@lru_cache(maxsize=1)
def package_dirs() -> tuple[str, ...]:
    """Folders that resolve ``package://example-robot-data/robots/...`` mesh URIs.

    Returns:
        One folder, ``.../cmeel.prefix/share`` (it contains ``example-robot-data/``).
    """
    dist = importlib.metadata.distribution("example-robot-data")
    return (str(Path(dist.locate_file("cmeel.prefix/share"))),)


def robots_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data (one sub-folder per robot)."""
    return Path(package_dirs()[0]) / "example-robot-data" / "robots"


def shipped_dir() -> Path:
    """The folder of the shipped robots: each ``<stem>.urdf`` there loads by its stem.

    An installed wheel carries them in ``pkm_pin/data/robots``; a source checkout (or an
    editable install) reads the repository's ``urdf/`` folder.
    """
    package = Path(__file__).resolve().parents[1]
    installed = package / "data" / "robots"
    return installed if installed.is_dir() else package.parent / "urdf"


def shipped_robots() -> dict[str, Path]:
    """Shipped robot name (file stem) -> URDF path."""
    folder = shipped_dir()
    return {p.stem: p for p in sorted(folder.glob("*.urdf"))} if folder.is_dir() else {}


def erd_urdfs() -> list[Path]:
    """Every URDF file of the installed example-robot-data, sorted by path."""
    return sorted(robots_dir().rglob("*.urdf"))


def unnamed_erd_urdfs() -> list[Path]:
    """The URDFs of the installed example-robot-data that no name of :data:`ERD_ROBOTS` loads
    (they load by path, with a fixed base unless ``base="free"``)."""
    root = robots_dir()
    named = {(root / entry.urdf).resolve() for entry in ERD_ROBOTS.values()}
    return [p for p in erd_urdfs() if p.resolve() not in named]


def available_robots() -> list[str]:
    """Sorted names accepted by :func:`~pkm_pin.robot.load_robot`: ERD entries whose files
    exist, and the shipped robots."""
    root = robots_dir()
    erd = {name for name, entry in ERD_ROBOTS.items() if (root / entry.urdf).is_file()}
    return sorted(erd | set(shipped_robots()))


def resolve(robot: str | Path) -> tuple[str, Path, RobotEntry | None, tuple[str, ...]]:
    """Name, URDF path, table entry (None off-table) and package dirs of a name or path.

    Raises:
        UnknownNameError: Neither a known name nor a path (lists the names).
        RobotFileError: A path that does not exist.
    """
    shipped = shipped_robots()
    if isinstance(robot, str) and robot in shipped:
        return robot, shipped[robot], None, (str(shipped_dir()),)
    if isinstance(robot, str) and robot in ERD_ROBOTS:
        entry = ERD_ROBOTS[robot]
        path = robots_dir() / entry.urdf
        if not path.is_file():
            raise UnknownNameError("robot", robot, available_robots())
        return robot, path, entry, package_dirs()
    text = str(robot)
    path_like = text.endswith((".urdf", ".xacro")) or "/" in text or "\\" in text
    if isinstance(robot, Path) or path_like:
        path = Path(robot).expanduser().resolve()
        kind = "xacro" if path.suffix == ".xacro" else "URDF"
        if not path.exists():
            raise RobotFileError(f"{kind} file not found: {path}")
        problem = input_problem(path)
        if problem is not None:
            raise RobotFileError(f"{kind} file {str(path)!r} {problem}")
        for name, p in shipped.items():  # a known file by path is the same robot as by name
            if p.resolve() == path:
                return name, path, None, (str(shipped_dir()),)
        root = robots_dir()
        for name, entry in ERD_ROBOTS.items():
            if (root / entry.urdf).resolve() == path:
                return name, path, entry, package_dirs()
        dirs = dict.fromkeys([str(path.parent), str(path.parent.parent), *package_dirs()])
        return _stem(path), path, None, tuple(dirs)
    raise UnknownNameError("robot", text, available_robots())


def mesh_problem(root, dirs: tuple[str, ...], links: list[str] | None = None) -> str | None:
    """Why pinocchio would fail to find a mesh of a URDF, without opening any mesh; or None.

    The ``filename`` of every ``<link>``'s visual and collision ``<mesh>`` is resolved as
    pinocchio's ``retrieveResourcePath`` does (``package://`` and ``model://`` URIs and
    relative paths searched in ``dirs``, then in ``ROS_PACKAGE_PATH`` and
    ``AMENT_PREFIX_PATH``'s ``share`` folders; ``file://`` URIs and absolute paths taken as
    they are), so that a missing mesh is refused when a robot loads while its meshes are only
    read on first use. Meshes that exist but do not parse are reported when they are read.

    Args:
        root: The parsed URDF (lxml ``<robot>`` element).
        dirs: The folders that resolve ``package://NAME/...`` URIs (they hold ``NAME/``).
        links: The link names in the order pinocchio visits them (its BODY frames), so that
            the mesh named is the one pinocchio would name; None: the file's order.

    Returns:
        The message of the first unresolved mesh (pinocchio's wording: visual meshes first),
        or None.
    """
    hints = list(dirs) + [d for d in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if d]
    hints += [f"{d}/share" for d in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if d]
    elements = {link.get("name"): link for link in root.iterfind("link")}
    order = (
        [elements[n] for n in links if n in elements] if links is not None else elements.values()
    )
    for kind, link in [(k, link) for k in ("visual", "collision") for link in order]:
        for mesh in link.iterfind(f"{kind}/geometry/mesh"):
            uri = (mesh.get("filename") or "").strip()
            scheme, sep, rest = uri.partition("://")
            if sep and scheme not in ("package", "model", "file"):
                return f"Schemes of form '{scheme}' are not handled (mesh {uri})"
            if sep and scheme == "file":
                found = rest
            elif sep or not os.path.isabs(uri):
                name = rest if sep else uri
                if sep and ".." in Path(name).parts:  # package://../../etc/passwd
                    return f"Mesh {uri} climbs out of its package folder ('..'): not read"
                found = next((f"{d}/{name}" for d in hints if os.path.exists(f"{d}/{name}")), "")
            else:
                found = uri
            if not found:
                return f"Mesh {uri} could not be found."
            if not os.path.exists(found):
                return f"Could not load resource {found}: no such file"
            problem = input_problem(found)
            if problem is not None:
                return f"Mesh {uri} ({found}) {problem}"
    return None


def _stem(path: Path) -> str:
    """``arm`` for ``arm.urdf``, ``arm.urdf.xacro`` and ``arm.xacro``."""
    name = path.name
    for suffix in (".xacro", ".urdf"):
        name = name.removesuffix(suffix)
    return name or path.stem


_XACRO_CACHE: dict[tuple, Path] = {}
_XACRO_DIR: list[Path] = []


def _xacro_dir() -> Path:
    """The process's temporary folder of generated URDFs (removed when the process exits)."""
    if not _XACRO_DIR:
        folder = Path(tempfile.mkdtemp(prefix="pkm_pin_xacro_"))
        atexit.register(shutil.rmtree, folder, True)
        _XACRO_DIR.append(folder)
    return _XACRO_DIR[0]


XACRO_NS = "{http://www.ros.org/wiki/xacro}"


def _check_xacro_args(path: Path, mappings: dict) -> None:
    """Refuse arguments the file does not declare (``<xacro:arg name=...>``), listing the ones
    it does; a file that includes others (which may declare more) is not checked."""
    if not mappings:
        return
    from lxml import etree

    parser = etree.XMLParser(resolve_entities=False, no_network=True)
    try:
        root = etree.parse(str(path), parser).getroot()
    except etree.XMLSyntaxError:
        return  # xacro itself says what is wrong with the file
    if next(root.iter(f"{XACRO_NS}include"), None) is not None:
        return
    declared = sorted({el.get("name") for el in root.iter(f"{XACRO_NS}arg") if el.get("name")})
    unknown = sorted(set(mappings) - set(declared))
    if unknown:
        raise OptionError(
            f"{', '.join(unknown)} not declared by {path.name} (its xacro:arg: "
            f"{', '.join(declared) or 'none'})",
            argument="xacro_args",
        )


def _xacro_error(path: Path, mappings: dict, exc: Exception) -> UrdfError:
    """One-line UrdfError of a failed expansion: the sandbox's own refusal when there is one
    (xacro wraps it), else xacro's message with its lines joined."""
    inner = exc
    for _ in range(20):  # xacro's wrappers, then the chain of causes
        if inner is None or isinstance(inner, UrdfError):
            break
        inner = getattr(inner, "exc", None) or inner.__cause__ or inner.__context__
    if isinstance(inner, UrdfError):
        return UrdfError(f"xacro cannot process {path.name}: {inner}")
    text = " ".join(str(exc).split())
    return UrdfError(f"xacro cannot process {path} with {mappings}: {text}")


def urdf_robot_name(path: Path) -> str | None:
    """The ``<robot name=...>`` of a URDF file, or None."""
    from lxml import etree

    parser = etree.XMLParser(resolve_entities=False, no_network=True)
    try:
        return etree.parse(str(path), parser).getroot().get("name") or None
    except etree.XMLSyntaxError:
        return None


def expand_xacro(
    path: str | Path,
    args: Mapping[str, str] | None = None,
    *,
    trust: bool = False,
    folders: tuple[str, ...] = (),
) -> Path:
    """Run xacro on ``path`` with the arguments ``args`` and write the URDF it makes.

    The URDF goes to a temporary folder of this process (never beside the xacro file) and stays
    there until the process exits, so that code which reloads a robot from its URDF path (the
    workspace sweeps) finds it. The same file, unchanged, with the same arguments, is expanded
    once.

    Args:
        path: The ``.xacro`` file (``$(find pkg)`` needs ROS and is not supported).
        args: xacro arguments, ``{"name": "ur5e"}`` for ``name:=ur5e``.
        trust: Run the file's expressions as xacro does (any Python, any file read); by
            default they must be arithmetic reading nothing outside the file's folder and
            ``folders`` (:mod:`pkm_pin.robot.xacro_sandbox`).
        folders: The package folders a trusted-by-default file may also read.

    Returns:
        The generated URDF, ``<tmp>/<n>/<stem>.urdf`` (``arm`` for ``arm.urdf.xacro``).

    Raises:
        MissingDependency: xacro is not installed (``pip install "pkm_pin[xacro]"``).
        RobotFileError: ``path`` does not exist.
        OptionError: An argument the file does not declare (the declared ones listed).
        UrdfError: Without ``trust``, an expression that is more than arithmetic, or a file
            read or included from outside the folders.
        UrdfError: xacro fails (unknown macro, missing argument, bad XML, ...).
    """
    path = Path(path).expanduser().resolve()
    if not path.is_file():
        raise RobotFileError(f"xacro file not found: {path}")
    mappings = {str(k): str(v) for k, v in (args or {}).items()}
    _check_xacro_args(path, mappings)
    problem = input_problem(path)
    if problem:
        raise RobotFileError(f"xacro file {str(path)!r}: {problem}")
    key = (str(path), path.stat().st_mtime_ns, tuple(sorted(mappings.items())), trust)
    cached = _XACRO_CACHE.get(key)
    if cached is not None and cached.is_file():
        return cached
    xacro = require("xacro", "xacro", "xacro input files")
    # a xacro file is a program: untrusted, only arithmetic on data, reading inside ``folders``
    sandbox = contextlib.nullcontext() if trust else sandboxed(xacro, [path.parent, *folders])
    try:
        with sandbox:
            text = xacro.process_file(str(path), mappings=mappings).toxml()
    except Exception as exc:  # xacro raises XacroException, XML and NameErrors, ...
        raise _xacro_error(path, mappings, exc) from None
    folder = _xacro_dir() / str(len(_XACRO_CACHE))
    folder.mkdir()
    out = folder / f"{_stem(path)}.urdf"
    out.write_text(text, encoding="utf-8")
    _XACRO_CACHE[key] = out
    return out
