"""Start-up (issue 10, target 4): what a command line or ``import pkm_pin`` loads, and geometry on
demand. These are tests of behaviour (which modules are imported, when meshes are read, what
the lazily built objects are), never of time: ``benchmarks/bench_startup.py`` times it."""

from __future__ import annotations

import dataclasses
import json
import pickle
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pkm_pin as pp
from pkm_pin.errors import RobotFileError
from pkm_pin.robot.registry import mesh_problem

ROOT = Path(__file__).resolve().parents[1]
PKGS = Path(__file__).parent / "data" / "xacro" / "pkgs"
STL = PKGS / "arm_meshes" / "meshes" / "link.stl"

#: never needed to build the parser or to run ``pkm-pin modes`` on a serial arm
HEAVY = (
    "matplotlib",
    "meshcat",
    "pkm_pin.viewer",
    "dask",
    "multiprocessing",
    "concurrent.futures.process",
    "scipy.io",
    "pkm_pin.sweep.run",
    "pkm_pin.analysis.dynamics",
)
#: a command's numerical stack: loaded when it runs, not to build the parser or ``--help``
STACK = ("scipy.sparse", "scipy.linalg", "pkm_pin.analysis", "pkm_pin.elastic")


def _loaded(code: str, watch) -> dict:
    """Run ``code`` in a fresh interpreter; which of ``watch`` it left in ``sys.modules``."""
    probe = (
        f"import sys, json\nsys.path.insert(0, {str(ROOT)!r})\n{code}\n"
        f"print(json.dumps([m for m in {list(watch)!r} if m in sys.modules]))"
    )
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.splitlines()[-1])


def test_building_the_parser_and_help_load_no_numerical_stack():
    code = (
        "import contextlib, io\nimport pkm_pin.cli as cli\ncli.build_parser()\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert cli.main(['--help']) == 0 and cli.main(['modes', '--help']) == 0\n"
        "    assert cli.main(['map', '--help']) == 0 and cli.main(['animate', '--help']) == 0"
    )
    assert _loaded(code, HEAVY + STACK) == []


def test_modes_command_loads_its_stack_only():
    code = (
        "import contextlib, io\nfrom pkm_pin.cli import main\nout = io.StringIO()\n"
        "with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):\n"
        "    assert main(['modes', 'ur5', '--count', '2']) == 0\n"
        "assert 'mode' in out.getvalue()"
    )
    assert _loaded(code, HEAVY + STACK) == list(STACK)


def test_import_pkm_pin_is_light_and_every_public_name_resolves():
    assert _loaded("import pkm_pin", ("numpy", "pinocchio", "scipy") + STACK) == []
    # a subpackage is an attribute of the package, as when it was imported eagerly
    code = "import pkm_pin\nassert pkm_pin.robot.registry.shipped_dir().is_dir()"
    assert _loaded(code, ("pkm_pin.robot", "scipy")) == ["pkm_pin.robot"]
    names = set(dir(pp))
    assert set(pp.__all__) <= names
    for name in pp.__all__:
        assert getattr(pp, name) is not None, name
    ns: dict = {}
    exec("from pkm_pin import *", ns)
    assert set(pp.__all__) <= set(ns)
    assert pp.Modes is pp.analysis.modal.Modes
    assert pp.cartesian_compliance is pp.analysis.cartesian_compliance
    assert pp.MATERIALS is pp.spec.materials.MATERIALS is pp.spec.MATERIALS
    from pkm_pin import modes

    assert modes.__module__ == "pkm_pin"
    with pytest.raises(AttributeError):
        pp.no_such_name  # noqa: B018
    from pkm_pin.analysis import frf  # the function: no submodule shares its name

    assert callable(frf) and not isinstance(frf, type(pp))
    import pkgutil

    for package in (pp, pp.analysis, pp.sweep, pp.design, pp.output, pp.linalg):
        modules = {m.name for m in pkgutil.iter_modules(package.__path__)}
        assert not modules & set(getattr(package, "__all__", ())), package.__name__


def test_cli_choices_are_the_library_choices():
    from pkm_pin.cli.options import CONDENSATION_CHOICES, MASS_CHOICES
    from pkm_pin.cli.pkm import EXECUTOR_CHOICES
    from pkm_pin.elastic.assembly import MASS_MODELS
    from pkm_pin.elastic.condensation import CONDENSATIONS
    from pkm_pin.sweep.run import EXECUTORS

    assert MASS_CHOICES == tuple(MASS_MODELS) and CONDENSATION_CHOICES == tuple(CONDENSATIONS)
    assert EXECUTOR_CHOICES == tuple(EXECUTORS)


# ---- geometry on demand ------------------------------------------------------------------------


@pytest.fixture
def builds(monkeypatch):
    """Count pinocchio's geometry builds by type (every build goes through this function)."""
    counts: dict = {}
    real = pin.buildGeomFromUrdf

    def counting(model, path, kind, *args, **kw):
        counts[kind] = counts.get(kind, 0) + 1
        return real(model, path, kind, *args, **kw)

    monkeypatch.setattr(pin, "buildGeomFromUrdf", counting)
    return counts


def _same_geometry(a: pin.GeometryModel, b: pin.GeometryModel) -> None:
    assert a.ngeoms == b.ngeoms
    for ga, gb in zip(a.geometryObjects, b.geometryObjects):
        assert (ga.name, ga.meshPath, ga.parentJoint, ga.parentFrame) == (
            gb.name,
            gb.meshPath,
            gb.parentJoint,
            gb.parentFrame,
        )
        np.testing.assert_array_equal(ga.placement.homogeneous, gb.placement.homogeneous)
        np.testing.assert_array_equal(ga.meshScale, gb.meshScale)


def test_meshes_are_read_on_first_access_only(builds):
    V, C = pin.GeometryType.VISUAL, pin.GeometryType.COLLISION
    robot = pp.load_robot("ur5")
    assert builds == {}
    spec = pp.default_spec(robot)  # the defaults size tubes from the collision geometry
    assert builds == {C: 1}
    # the embedded defaults are those of an eagerly built collision model
    direct = dict(package_dirs=list(robot.package_dirs))
    eager = dataclasses.replace(
        pp.load_robot("ur5", geometry=False),
        collision_model=pin.buildGeomFromUrdf(robot.model, str(robot.urdf_path), C, **direct),
    )
    ref = pp.default_spec(eager)
    for link, over in spec.links.items():
        assert over.get("section") == ref.links[link].get("section"), link
    builds.clear()
    visual = robot.visual_model
    assert builds == {V: 1} and robot.visual_model is visual and builds == {V: 1}
    _same_geometry(visual, pin.buildGeomFromUrdf(robot.model, str(robot.urdf_path), V, **direct))
    _same_geometry(robot.collision_model, eager.collision_model)


def test_concurrent_first_access_builds_once(builds):
    robot = pp.load_robot("ur5")
    barrier, got = threading.Barrier(6), []

    def read():
        barrier.wait()
        got.append(robot.visual_model)

    threads = [threading.Thread(target=read) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert builds == {pin.GeometryType.VISUAL: 1}
    assert len(got) == 6 and all(g is got[0] for g in got)


def test_lazy_robot_stays_frozen_pickles_and_replaces(builds):
    robot = pp.load_robot("ur5")
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.visual_model = None
    copy = pickle.loads(pickle.dumps(robot))
    assert builds == {}  # pickling keeps the recipe, it does not read the meshes
    assert copy.visual_model.ngeoms == robot.visual_model.ngeoms > 0
    assert dataclasses.replace(robot, name="other").visual_model is robot.visual_model
    bare = pp.load_robot("ur5", geometry=False)
    assert bare.visual_model is None and bare.collision_model is None
    assert "ur5" in repr(robot)
    assert builds == {pin.GeometryType.VISUAL: 2, pin.GeometryType.COLLISION: 1}


def test_pkm_poses_are_closed_without_reading_meshes(builds):
    robot = pp.load_robot("five_bar")
    assert robot.poses and builds == {}
    np.testing.assert_array_equal(robot.q0, robot.poses["home"])


_URDF = """<robot name="m"><link name="base"/><link name="arm"><inertial><mass value="1"/>
<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
<{kind}><geometry><mesh filename="{uri}"/></geometry></{kind}></link>
<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""

URIS = [
    "package://arm_meshes/meshes/link.stl",
    "model://arm_meshes/meshes/link.stl",
    "package://nowhere/x.stl",
    str(STL),
    "/nonexistent/x.stl",
    f"file://{STL}",
    "file:///nonexistent/x.stl",
    "meshes/link.stl",
    "meshes/none.stl",
    "http://host/x.stl",
]


@pytest.mark.parametrize("kind", ["visual", "collision"])
@pytest.mark.parametrize("uri", URIS)
def test_missing_mesh_check_agrees_with_pinocchio(tmp_path, monkeypatch, kind, uri):
    """The load-time check finds a mesh exactly when pinocchio's own build does."""
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    path = tmp_path / "m.urdf"
    path.write_text(_URDF.format(kind=kind, uri=uri))
    dirs = (str(PKGS), str(PKGS / "arm_meshes"))
    model = pin.buildModelFromUrdf(str(path))
    geom = pin.GeometryType.VISUAL if kind == "visual" else pin.GeometryType.COLLISION
    try:
        pin.buildGeomFromUrdf(model, str(path), geom, package_dirs=list(dirs))
        pinocchio_ok = True
    except ValueError:
        pinocchio_ok = False
    from lxml import etree

    assert (mesh_problem(etree.parse(str(path)).getroot(), dirs) is None) == pinocchio_ok
    if pinocchio_ok:
        robot = pp.load_robot(path, package_dirs=dirs)
        assert getattr(robot, f"{kind}_model").ngeoms == 1
    else:
        with pytest.raises(RobotFileError):
            pp.load_robot(path, package_dirs=dirs)
