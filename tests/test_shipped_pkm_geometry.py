"""Geometry of the shipped closed-loop robots (urdf/*.urdf + urdf/*.toml).

Independent of pkm_pin: pinocchio (FK, frame placements, Jacobians), an lxml read of the
``pkm:`` extension (urdf/README.md) and tomllib. The loop closures are written here:
revolute loop joint = 3 position rows + 2 axis-alignment rows, spherical = 3 position rows.

What is shown numerically:
- every named pose closes all loops and puts the task frame on the pose's task values to
  round-off (urdf/README.md: home and offset closed to ~1e-15);
- Schoenflies 3T1R: the null space of the stacked closure Jacobian has dimension 4 and maps to
  platform twists of rank 4 with zero rx, ry (< 1e-9), at home, at the offset pose and at
  random closed poses reached along the null space; each leg's twist system has rank 5 and
  its constraint wrench is a pure couple about the leg's radial axis; locking the four
  actuated joints leaves no mobility (no parallel singularity; the smallest singular value of
  the locked closure Jacobian is printed, ``pytest -s``);
- with its actuator locked each leg transmits one more wrench, whose (fz, mz) at the tcp
  decide the rotation about z: legs 2 and 4 of the shipped (mirrored, C2v) machine flip mz and
  keep fz, so the four span the (fz, mz) plane. The non-shipped C4 variant
  ``schoenflies_3t1r_pinwheel`` (``make_pkms.py --variants``: four identical legs) gives all
  four legs the same (fz, mz): at every pose on the central axis (home, "axis") its locked
  robot keeps the screw about that axis of pitch -mz/fz, and is rigid off the axis ("offset");
- Delta: mobility 3, platform twists pure translations of rank 3, no mobility when locked;
- five-bar: mobility 2, tip twists in the x-y plane of rank 2, no mobility when locked;
- the TOML elastic specs follow the key contract, lock exactly the actuated joints, and give
  every flexible link the tube whose mass and inertia are the URDF's (single source of truth);
- the files are what ``urdf/make_pkms.py`` writes (deterministic generator, up to date).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

from pkm_pin.spec.materials import MATERIALS, material_from_dict

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib  # type: ignore[no-redef]

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"
NS = "{urn:pkm_pin}"
ROBOTS = ("schoenflies_3t1r", "five_bar", "delta")
VARIANTS = ("schoenflies_3t1r_pinwheel",)  # written by make_pkms.py --variants only (not shipped)
ROWS = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}  # LOCAL_WORLD_ALIGNED twist rows

# Tolerances (tests/tolerances.py): the Jacobians here are small (<= 40 columns) with
# |J|_2 < 10 (m/rad and 1/rad rows of metre-sized machines).
#: the generator's stopping criterion on the stacked closure + task residual (m, cosines, rad):
#: ``PoseSolver.solve(tol=1e-13)`` in urdf/generator/pose_solver.py; every stored pose and every
#: pose :meth:`Mech.close` reaches is closed to it, whatever the CPU's kernels
SOLVE_TOL = 1e-13
#: a zero singular value of an exactly rank-deficient Jacobian comes out at most n eps |J|_2
#: (< 1e-13 for n <= 40 and |J| < 10); the nonzero ones are asserted >= 1e-4: a rank decision at
#: RANK_RTOL s_max sits five decades from either edge
ZERO_SV = 1e-12
RANK_RTOL = 1e-9
#: round-off of a computed null-space basis and of the twists it maps to: Wedin's sin-theta
#: bound eps |J| / gap (gap = the smallest nonzero singular value, asserted >= 1e-4) and the
#: closure residual SOLVE_TOL / gap: <= 1e-9 together
NULL_TOL = 1e-9
#: a number written with ``repr`` or an arithmetic of a few roundings (``Rz(psi) @ v``): a few ulps
ULPS = 8 * np.finfo(float).eps


def floats(text):
    return np.array([float(v) for v in text.split()])


def se3(origin):
    if origin is None:
        return pin.SE3.Identity()
    xyz = floats(origin.get("xyz", "0 0 0"))
    rpy = floats(origin.get("rpy", "0 0 0"))
    return pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)


class Mech:
    """A shipped URDF: pinocchio model of its tree, its loop joints, actuation, task, poses."""

    def __init__(self, stem, folder=URDF_DIR):
        self.stem = stem
        self.folder = Path(folder)
        self.path = self.folder / f"{stem}.urdf"
        parser = etree.XMLParser(resolve_entities=False, no_network=True)
        self.root = etree.parse(str(self.path), parser).getroot()
        self.model = pin.buildModelFromUrdf(str(self.path))
        self.names = list(self.model.names)[1:]
        self.loops = []
        for lj in self.root.iter(f"{NS}loop_joint"):
            sides = []
            for tag in ("link_a", "link_b"):
                el = lj.find(f"{NS}{tag}")
                link = el.get("link")
                fid = self.model.getFrameId(link, pin.BODY)
                assert fid < self.model.nframes, f"{lj.get('name')}: unknown link {link}"
                f = self.model.frames[fid]
                sides.append(
                    self.model.addFrame(
                        pin.Frame(
                            f"{lj.get('name')}_{tag}",
                            f.parentJoint,
                            fid,
                            f.placement * se3(el.find("origin")),
                            pin.OP_FRAME,
                        )
                    )
                )
            ax = lj.find("axis")
            axis = floats(ax.get("xyz")) if ax is not None else None
            self.loops.append(
                dict(
                    name=lj.get("name"),
                    type=lj.get("type"),
                    fa=sides[0],
                    fb=sides[1],
                    link_a=lj.find(f"{NS}link_a").get("link"),
                    link_b=lj.find(f"{NS}link_b").get("link"),
                    axis=axis,
                )
            )
        self.data = self.model.createData()
        self.actuated = self.root.find(f"{NS}actuated").get("joints").split()
        task = self.root.find(f"{NS}task")
        self.task_frame = self.model.getFrameId(task.get("frame"))
        self.dofs = task.get("dofs").split()
        self.poses = {
            p.get("name"): (floats(p.get("q")), floats(p.get("task")))
            for p in self.root.iter(f"{NS}pose")
        }

    # -- kinematics ---------------------------------------------------------------------------
    def update(self, q):
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)

    def jac(self, fid):
        return pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)

    def closure(self, q, loops=None):
        """Stacked loop residual r(q) and Jacobian dr/dq (after update at q)."""
        self.update(q)
        rs, Js = [], []
        for lp in loops or self.loops:
            Ma, Mb = self.data.oMf[lp["fa"]], self.data.oMf[lp["fb"]]
            Ja, Jb = self.jac(lp["fa"]), self.jac(lp["fb"])
            rs.append(Ma.translation - Mb.translation)  # the joint centres coincide
            Js.append(Ja[:3] - Jb[:3])
            if lp["type"] == "revolute":
                # the axis seen from B stays normal to two directions normal to the axis seen from A
                e = lp["axis"] / np.linalg.norm(lp["axis"])
                n1 = np.cross(e, [0.0, 0.0, 1.0] if abs(e[2]) < 0.9 else [1.0, 0.0, 0.0])
                n1 /= np.linalg.norm(n1)
                n2 = np.cross(e, n1)
                eb = Mb.rotation @ e
                for n in (n1, n2):
                    na = Ma.rotation @ n
                    rs.append([na @ eb])  # d(na . eb) = (w_a - w_b) . (na x eb)
                    Js.append((np.cross(na, eb) @ (Ja[3:] - Jb[3:]))[None, :])
            else:
                assert lp["type"] == "spherical", lp["type"]
        return np.concatenate(rs), np.vstack(Js)

    def task_value(self, q):
        self.update(q)
        M = self.data.oMf[self.task_frame]
        rpy = pin.rpy.matrixToRpy(M.rotation)  # R = Rz(rz) Ry(ry) Rx(rx)
        full = np.concatenate([M.translation, rpy])
        return np.array([full[ROWS[d]] for d in self.dofs])

    def close(self, q, tol=SOLVE_TOL, iters=30):
        """Gauss-Newton with minimum-norm steps on the loop residual alone."""
        q = np.array(q, float)
        for _ in range(iters):
            r, J = self.closure(q)
            if np.linalg.norm(r) < tol:
                return q
            q = q - np.linalg.lstsq(J, r, rcond=1e-10)[0]
        raise AssertionError(
            f"{self.stem}: closure did not converge, |r| = {np.linalg.norm(r):.2e}"
        )

    def null_space(self, q, columns=None):
        """Orthonormal null space of the closure Jacobian (optionally of some columns only),
        and the singular-value gap around its rank (largest 'zero', smallest nonzero)."""
        _, J = self.closure(q)
        if columns is not None:
            J = J[:, columns]
        _, s, Vt = np.linalg.svd(J)
        rank = int(np.sum(s > RANK_RTOL * s[0]))
        s_full = np.concatenate([s, np.zeros(J.shape[1] - len(s))])
        zero = s_full[rank:].max() if rank < J.shape[1] else 0.0
        return Vt[rank:].T, zero, s[rank - 1]

    def random_closed_poses(self, n, seed, step=0.3):
        """Closed poses reached from home along random null-space directions, then re-closed."""
        rng = np.random.default_rng(seed)
        q = self.poses["home"][0]
        out = []
        for _ in range(n):
            N, _, _ = self.null_space(q)
            q = self.close(q + N @ rng.normal(scale=step, size=N.shape[1]))
            out.append(q)
        return out

    def idx(self, names):
        return [self.names.index(n) for n in names]


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """Folder with what ``make_pkms.py --variants`` writes (the shipped files + the variants)."""
    out = tmp_path_factory.mktemp("generated")
    subprocess.run(
        [sys.executable, str(URDF_DIR / "make_pkms.py"), "--variants", "--out", str(out)],
        check=True,
        capture_output=True,
        timeout=60,
    )
    return out


@pytest.fixture(scope="module", params=ROBOTS + VARIANTS)
def mech(request, generated):
    return Mech(request.param, generated if request.param in VARIANTS else URDF_DIR)


@pytest.fixture(scope="module")
def s3t1r():
    return Mech("schoenflies_3t1r")


@pytest.fixture(scope="module")
def pinwheel(generated):
    return Mech("schoenflies_3t1r_pinwheel", generated)


@pytest.fixture(scope="module", params=("schoenflies_3t1r", "schoenflies_3t1r_pinwheel"))
def any3t1r(request, generated):
    return Mech(request.param, generated if request.param in VARIANTS else URDF_DIR)


@pytest.fixture(scope="module")
def delta():
    return Mech("delta")


@pytest.fixture(scope="module")
def five_bar():
    return Mech("five_bar")


def closed_poses(m, n_random=3, seed=7):
    return [*(m.poses[p][0] for p in m.poses), *m.random_closed_poses(n_random, seed)]


# ------------------------------------------------------------------------------ files and tree
def test_urdf_tree_and_extension(mech):
    m = mech
    movable = [j.get("name") for j in m.root.findall("joint") if j.get("type") != "fixed"]
    assert m.names == movable, "pinocchio joint order must be the file order (pose q order)"
    assert m.model.nq == m.model.nv == len(movable)
    for j in m.root.findall("joint"):
        assert j.get("type") in ("revolute", "fixed"), j.get("name")
        if j.get("type") == "revolute":
            axis = floats(j.find("axis").get("xyz"))
            assert sorted(np.abs(axis)) == [0.0, 0.0, 1.0] and axis.max() == 1.0, (
                j.get("name"),
                axis,
            )
    for name in m.names:
        assert m.model.joints[m.model.getJointId(name)].shortname() in (
            "JointModelRX",
            "JointModelRY",
            "JointModelRZ",
        )
    links = {l.get("name"): l for l in m.root.findall("link")}
    for name, l in links.items():
        for tag in ("visual", "collision"):
            for geo in l.iterfind(f"{tag}/geometry"):
                kinds = [g.tag for g in geo]
                assert kinds and set(kinds) <= {"box", "cylinder", "sphere"}, (
                    name,
                    kinds,
                )  # no mesh/capsule
        if l.find("inertial") is not None:
            assert l.find("visual") is not None and l.find("collision") is not None, name
    joint_names = set(m.names) | {lp["name"] for lp in m.loops}
    assert len(joint_names) == len(m.names) + len(m.loops), "loop joint names must be unique"
    assert set(m.actuated) <= set(m.names)
    for lp in m.loops:
        assert lp["type"] in ("revolute", "spherical")
        assert {lp["link_a"], lp["link_b"]} <= set(links)
    assert set(m.poses) >= {"home", "offset"}
    assert m.model.frames[m.task_frame].name == "tcp"


def test_poses_close_the_loops_and_hit_the_task(mech):
    """Every pose closes its loops and hits its task to the generator's criterion SOLVE_TOL on
    any CPU (urdf/README.md: measured ~1e-15 for home and offset, the last Gauss-Newton step
    converging quadratically; only SOLVE_TOL is guaranteed)."""
    m = mech
    assert {"home", "offset"} <= set(m.poses)
    for name, (q, task) in m.poses.items():
        assert q.shape == (m.model.nq,)
        r, _ = m.closure(q)
        t = m.task_value(q) - task
        assert np.linalg.norm(np.r_[r, t]) < SOLVE_TOL, (name, np.abs(r).max(), np.abs(t).max())


NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def solve_bound(m):
    """How far two machines' solves of the same pose may land apart (rad): each stops at
    ``|r| < SOLVE_TOL``, so ``|q_1 - q_2| <= 2 SOLVE_TOL / sigma_min`` of the stacked closure +
    task Jacobian (the smallest over the file's poses)."""
    smallest = np.inf
    for q, _ in m.poses.values():
        _, Jc = m.closure(q)
        Jt = m.jac(m.task_frame)[[ROWS[d] for d in m.dofs]]
        smallest = min(smallest, np.linalg.svd(np.vstack([Jc, Jt]), compute_uv=False)[-1])
    return 2 * SOLVE_TOL / smallest


COMMENT = re.compile(r"<!--.*?-->|#[^\n]*", re.S)


def _numbers(text: str) -> tuple[str, np.ndarray, np.ndarray, list[str]]:
    """The text with every number replaced by ``@``, the numbers, the half unit of the last
    digit of those inside comments (written with fixed decimals, ``.6f``; 0 elsewhere, where
    numbers are ``repr``s: exact), and the number tokens."""
    parts, pos = [], 0
    for c in COMMENT.finditer(text):
        parts += [(text[pos : c.start()], False), (c.group(), True)]
        pos = c.end()
    parts.append((text[pos:], False))
    words, values, half, tokens = [], [], [], []
    for part, comment in parts:
        found = NUMBER.findall(part)
        tokens += found
        values += [float(t) for t in found]
        half += [
            0.5 * 10.0 ** -len(t.split(".")[1]) if comment and "." in t else 0.0 for t in found
        ]
        words.append(NUMBER.sub("@", part))
    return "".join(words), np.array(values), np.array(half), tokens


def assert_same_numbers(new: str, old: str, atol: float, what: str):
    """The two texts agree word for word outside their numbers, and number by number within
    ``atol`` + a few ulps (+ half a unit of the last digit written in comments: a ``.6f``
    value may round the other way). The solved poses go through LAPACK (least-squares steps),
    whose last bits differ between CPUs' kernels: a byte comparison fails on another machine."""
    w_new, x, _, a = _numbers(new)
    w_old, y, half, b = _numbers(old)
    assert w_new == w_old, f"{what} is stale: run make_pkms.py"
    bad = np.flatnonzero(np.abs(x - y) > atol + ULPS * np.abs(y) + half)
    assert bad.size == 0, f"{what} is stale (run make_pkms.py): {[(a[i], b[i]) for i in bad[:5]]}"


def test_generator_is_deterministic_and_files_are_current(tmp_path, generated):
    subprocess.run(
        [sys.executable, str(URDF_DIR / "make_pkms.py"), "--out", str(tmp_path)],
        check=True,
        capture_output=True,
        timeout=60,
    )
    for stem in ROBOTS:
        atol = solve_bound(Mech(stem))
        assert atol < 1e-10  # the poses are well conditioned: the bound still sees an edit
        for ext in ("urdf", "toml"):
            new = (tmp_path / f"{stem}.{ext}").read_text(encoding="utf-8")
            old = (URDF_DIR / f"{stem}.{ext}").read_text(encoding="utf-8")
            assert_same_numbers(new, old, atol, f"urdf/{stem}.{ext}")
            # the same code on the same machine: bit for bit
            assert (generated / f"{stem}.{ext}").read_text(encoding="utf-8") == new, (
                f"--variants changes {stem}.{ext}"
            )
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        f"{s}.{e}" for s in ROBOTS for e in ("urdf", "toml")
    )
    for stem in VARIANTS:  # not shipped: urdf/ holds only the robots that load by name
        assert not (URDF_DIR / f"{stem}.urdf").exists() and (generated / f"{stem}.urdf").is_file()


def test_the_file_comparison_sees_an_edit():
    """:func:`assert_same_numbers` is no check that cannot fail: a moved joint (1 um), a
    changed word and a pose off by 1e-9 rad are all caught."""
    text = (URDF_DIR / "five_bar.urdf").read_text(encoding="utf-8")
    atol = solve_bound(Mech("five_bar"))
    assert_same_numbers(text, text, atol, "same")
    first = NUMBER.search(text[text.index("<origin xyz=") :])
    start = text.index("<origin xyz=") + first.start()
    moved = text[:start] + repr(float(first.group()) + 1e-6) + text[start + len(first.group()) :]
    with pytest.raises(AssertionError, match="stale"):
        assert_same_numbers(moved, text, atol, "moved")
    with pytest.raises(AssertionError, match="stale"):
        assert_same_numbers(text.replace("revolute", "prismatic", 1), text, atol, "word")
    pose = re.search(r'q="([^"]+)"', text)
    q = floats(pose.group(1))
    q[0] += 1e-9
    shifted = text.replace(pose.group(1), " ".join(repr(float(v)) for v in q), 1)
    with pytest.raises(AssertionError, match="stale"):
        assert_same_numbers(shifted, text, atol, "pose")


# ------------------------------------------------------------------------------ Schoenflies 3T1R
def test_schoenflies_home_is_symmetric(any3t1r):
    m = any3t1r
    tol = solve_bound(m)  # each leg's angles within it of the exactly symmetric solution
    mirror = m.stem == "schoenflies_3t1r"
    q = dict(zip(m.names, m.poses["home"][0]))
    for i in (2, 3, 4):
        for part in ("actuated", "elbow", "pi_in_top", "pi_in_bottom", "pi_out_top"):
            assert q[f"leg{i}_{part}"] == pytest.approx(q[f"leg1_{part}"], rel=0, abs=2 * tol)
        # shipped: legs 2 and 4 are mirror images of legs 1 and 3 (the swivel turns the other
        # way); pinwheel: four identical legs
        sign = (-1) ** (i + 1) if mirror else 1
        assert q[f"leg{i}_swivel"] == pytest.approx(sign * q["leg1_swivel"], rel=0, abs=2 * tol)
    # the parallelogram keeps the output link parallel to the input link
    for i in range(1, 5):
        assert q[f"leg{i}_pi_in_top"] == pytest.approx(
            q[f"leg{i}_pi_in_bottom"], rel=0, abs=2 * tol
        )
    np.testing.assert_array_equal(m.poses["home"][1], [0, 0, -0.5, 0])  # the target, as written


def assert_3t1r(m, q):
    """Actuators free: mobility 4, platform twists of rank 4 in x y z rz, none in rx ry."""
    r, _ = m.closure(q)
    assert np.linalg.norm(r) < SOLVE_TOL
    N, zero, smallest = m.null_space(q)
    assert N.shape[1] == 4, N.shape
    assert zero < ZERO_SV and smallest > 1e-3, (zero, smallest)  # a clear rank gap
    T = m.jac(m.task_frame) @ N  # platform twists [v; w] of the closed mechanism
    assert np.abs(T[3:5]).max() < NULL_TOL, np.abs(T[3:5]).max()  # no rotation about x or y
    s = np.linalg.svd(T[[0, 1, 2, 5]], compute_uv=False)
    assert s[-1] > 1e-3 * s[0], s  # x, y, z, rz all reachable: rank 4


def locked(m, q):
    """Null space of the closure Jacobian with the actuated columns removed (as joint rates of
    the whole model) and its smallest singular value (m/rad and 1/rad rows)."""
    act = m.idx(m.actuated)
    passive = [i for i in range(m.model.nv) if i not in act]
    Nl, _, _ = m.null_space(q, passive)
    _, J = m.closure(q)
    N = np.zeros((m.model.nv, Nl.shape[1]))
    N[passive] = Nl
    return N, np.linalg.svd(J[:, passive], compute_uv=False)[-1]


def test_schoenflies_mobility_is_3t1r(s3t1r):
    m = s3t1r
    report = []
    for k, q in enumerate(closed_poses(m)):
        assert_3t1r(m, q)
        # the four actuated joints fix the platform: no mobility left when they are locked
        Nl, smallest = locked(m, q)
        report.append(f"{[*m.poses, 'random'][min(k, len(m.poses))]} {smallest:.4g}")
        assert Nl.shape[1] == 0 and smallest > 1e-4, smallest
        if k < len(m.poses):  # home and offset: well away from singularities (0.030, 0.026)
            assert smallest > 0.02, (k, smallest)
    print(
        "\nschoenflies_3t1r, smallest singular value of the locked closure Jacobian:",
        ", ".join(report),
    )


def leg_twists(m, q, i):
    """Twists [v; w] at the tcp that leg i allows its platform (its parallelogram closed), as the
    columns of tw, and the actuated joint rate of each column (row act)."""
    m.update(q)
    p_tcp = m.data.oMf[m.task_frame].translation
    cols = [k for k, n in enumerate(m.names) if n.startswith(f"leg{i}_")]
    pi = [lp for lp in m.loops if lp["name"] == f"leg{i}_pi_out_bottom"]
    _, Jpi = m.closure(q, pi)
    _, s, Vt = np.linalg.svd(Jpi[:, cols])
    Npi = Vt[int(np.sum(s > RANK_RTOL * s[0])) :].T  # leg motions with its parallelogram closed
    assert Npi.shape[1] == len(cols) - 2  # a planar four-bar: 2 independent rows of 5
    m.update(q)
    act = Npi[[cols.index(m.names.index(f"leg{i}_actuated"))]]
    if i == 1 and "leg1_platform" in m.names:  # leg 1 reaches the platform in the tree
        return m.jac(m.task_frame)[:, cols] @ Npi, act
    # legs closing on the platform: distal link twist + the platform loop revolute, at the tcp
    lp = [lp for lp in m.loops if lp["name"] == f"leg{i}_platform"][0]
    Ma = m.data.oMf[lp["fa"]]
    Ja = m.jac(lp["fa"])[:, cols] @ Npi
    d = p_tcp - Ma.translation
    v = Ja[:3] + np.cross(Ja[3:].T, d).T
    e = Ma.rotation @ (lp["axis"] / np.linalg.norm(lp["axis"]))
    tw = np.hstack([np.vstack([v, Ja[3:]]), np.concatenate([np.cross(e, d), e])[:, None]])
    return tw, np.hstack([act, [[0.0]]])


def test_schoenflies_legs_have_rank_5_and_a_radial_constraint_couple(any3t1r):
    m = any3t1r
    for q in closed_poses(m, n_random=2, seed=11):
        for i in range(1, 5):
            tw, _ = leg_twists(m, q, i)
            s = np.linalg.svd(tw, compute_uv=False)
            rank = int(np.sum(s > RANK_RTOL * s[0]))
            assert rank == 5, (i, s)
            # the reciprocal wrench (f, c) at the tcp: f . v + c . w = 0 for every leg twist
            U, _, _ = np.linalg.svd(np.vstack([tw[:3], tw[3:]]))
            w = U[:, -1]
            f, c = w[:3], w[3:]
            e_i = m.data.oMi[m.model.getJointId(f"leg{i}_actuated")].rotation[:, 1]  # actuated axis
            assert np.linalg.norm(f) < NULL_TOL, (i, f)  # a pure couple ...
            assert abs(c @ [0, 0, 1]) < NULL_TOL and abs(c @ e_i) < NULL_TOL, (
                i,
                c,
            )  # ... about r_i = e_i x z


def fz_mz(m, q):
    """Per leg, with its actuator locked: the (fz, mz) direction (unit, fz >= 0) of its wrenches
    at the tcp. A locked leg allows 4 twists and so transmits 2 wrenches: the constraint couple
    about its radial axis (fz = mz = 0) and the actuation wrench, so the direction is one line."""
    out = []
    for i in range(1, 5):
        tw, act = leg_twists(m, q, i)
        _, s, Vt = np.linalg.svd(act)
        L = tw @ Vt[1:].T  # leg twists with the actuated joint at rest
        U, s, _ = np.linalg.svd(L)
        assert int(np.sum(s > RANK_RTOL * s[0])) == 4, (i, s)
        W = U[:, 4:]  # 6 x 2: wrenches [f; c] with f . v + c . w = 0 for every locked twist
        assert np.allclose(W.T @ L, 0, atol=NULL_TOL)
        u, sw, _ = np.linalg.svd(W[[2, 5]])
        assert sw[1] < RANK_RTOL * sw[0], (i, sw)  # (fz, mz) of the two wrenches: one line
        out.append(u[:, 0] * np.sign(u[0, 0]))
    return np.array(out)


def test_schoenflies_actuation_wrenches_span_fz_mz_only_when_mirrored(any3t1r):
    m = any3t1r
    d = fz_mz(m, m.poses["home"][0])
    cross = [d[0, 0] * d[i, 1] - d[0, 1] * d[i, 0] for i in range(4)]
    if m.stem == "schoenflies_3t1r":
        # legs 3 = leg 1 rotated by 180 deg; legs 2 and 4 its mirror images: mz flips, fz stays
        np.testing.assert_allclose(d[2], d[0], atol=NULL_TOL)
        np.testing.assert_allclose(d[[1, 3]], [[d[0, 0], -d[0, 1]]] * 2, atol=NULL_TOL)
        assert abs(cross[1]) > 0.1, cross  # the four span the (fz, mz) plane: vz and rz are held
    else:
        # four identical legs turned about z: all four wrenches have the same (fz, mz)
        np.testing.assert_allclose(d, [d[0]] * 4, atol=NULL_TOL)
        assert np.abs(cross).max() < NULL_TOL, cross


def test_pinwheel_is_singular_on_the_central_axis(pinwheel):
    m = pinwheel
    for name in ("home", "axis"):
        q, task = m.poses[name]
        assert task[0] == 0.0 and task[1] == 0.0  # on the central axis (the targets as written)
        assert_3t1r(m, q)
        Nl, smallest = locked(m, q)
        assert Nl.shape[1] == 1 and smallest < ZERO_SV, (name, Nl.shape, smallest)
        m.update(q)
        T = m.jac(m.task_frame) @ Nl[:, 0]
        T = T / T[5]
        # the free motion: a screw about the central axis (no x, y, rx, ry), pitch -mz/fz
        assert np.abs(T[[0, 1, 3, 4]]).max() < NULL_TOL, T
        fz, mz = fz_mz(m, q)[0]
        assert T[2] == pytest.approx(-mz / fz, rel=0, abs=NULL_TOL), (T[2], -mz / fz)
        print(
            f"\npinwheel at {name}: locked smallest sv {smallest:.1e}, "
            f"free screw pitch {T[2]:.5f} m/rad"
        )
    q = m.poses["offset"][0]  # off the axis: regular (but close to the singular axis: small sv)
    assert_3t1r(m, q)
    Nl, smallest = locked(m, q)
    assert Nl.shape[1] == 0 and smallest > 1e-4, smallest
    for q in m.random_closed_poses(3, seed=7):
        assert_3t1r(m, q)


# ------------------------------------------------------------------------------------- Delta
def test_delta_mobility_is_3t(delta):
    m = delta
    act = m.idx(m.actuated)
    passive = [i for i in range(m.model.nv) if i not in act]
    q = dict(zip(m.names, m.poses["home"][0]))
    for i in (2, 3):
        assert q[f"leg{i}_actuated"] == pytest.approx(
            q["leg1_actuated"], rel=0, abs=2 * solve_bound(m)
        )
    for qq in closed_poses(m):
        N, zero, smallest = m.null_space(qq)
        assert N.shape[1] == 3 and zero < ZERO_SV and smallest > 1e-3, (N.shape, zero, smallest)
        T = m.jac(m.task_frame) @ N
        assert np.abs(T[3:]).max() < NULL_TOL, np.abs(T[3:]).max()  # the platform never rotates
        s = np.linalg.svd(T[:3], compute_uv=False)
        assert s[-1] > 1e-3 * s[0], s
        Nl, _, smallest = m.null_space(qq, passive)
        assert Nl.shape[1] == 0 and smallest > 1e-4, smallest
        # the platform stays parallel to the base
        m.update(qq)
        np.testing.assert_allclose(
            m.data.oMf[m.task_frame].rotation, np.eye(3), rtol=0, atol=NULL_TOL
        )


# ---------------------------------------------------------------------------------- five-bar
def test_five_bar_mobility_is_planar_2dof(five_bar):
    m = five_bar
    act = m.idx(m.actuated)
    passive = [i for i in range(m.model.nv) if i not in act]
    for q in closed_poses(m):
        N, zero, smallest = m.null_space(q)
        assert N.shape[1] == 2 and zero < ZERO_SV and smallest > 1e-3
        T = m.jac(m.task_frame) @ N
        # in the x-y plane: z-axis joints give exact zeros in the rows vz, wx, wy of J
        assert np.abs(T[[2, 3, 4]]).max() == 0.0
        s = np.linalg.svd(T[:2], compute_uv=False)
        assert s[-1] > 1e-3 * s[0], s
        assert m.null_space(q, passive)[0].shape[1] == 0


# ------------------------------------------------------------------------------ TOML elastic data
LINK_KEYS = {"flexible", "material", "section", "elements", "mass", "tip", "rotary_inertia"}


def beam_ends(m, link):
    """Ends of a flexible link's straight beams in its frame: child joint origins, loop points."""
    ends = [
        floats(j.find("origin").get("xyz"))
        for j in m.root.findall("joint")
        if j.find("parent").get("link") == link
        and (
            j.get("type") != "fixed"
            or m.root.find(f"link[@name='{j.find('child').get('link')}']/inertial") is not None
        )
    ]
    for lj in m.root.iter(f"{NS}loop_joint"):
        for tag in ("link_a", "link_b"):
            el = lj.find(f"{NS}{tag}")
            if el.get("link") == link:
                ends.append(floats(el.find("origin").get("xyz")))
    return ends


def test_toml_spec_matches_the_urdf(mech):
    m = mech
    spec = tomllib.loads((m.folder / f"{m.stem}.toml").read_text(encoding="utf-8"))
    assert set(spec) <= {"materials", "defaults", "links", "joints", "masses"}
    for name, mat in spec["materials"].items():
        assert set(mat) == {"E", "nu", "rho", "yield_strength"}, name
        # the preset it is named after, its yield strength too
        assert material_from_dict(mat, name=name) == MATERIALS[name], name
    d = spec["defaults"]
    assert set(d) <= LINK_KEYS and d["flexible"] is True and d["mass"] == "material"
    assert d["section"]["shape"] == "tube"
    joints = spec["joints"]
    assert joints["default"] == "passive"
    tables = {k: v for k, v in joints.items() if isinstance(v, dict)}
    assert {k for k, v in tables.items() if v.get("state") == "locked"} == set(m.actuated)
    assert set(tables) == set(m.actuated)
    urdf_links = {l.get("name"): l for l in m.root.findall("link")}
    for name, ov in spec.get("links", {}).items():
        assert name in urdf_links and set(ov) <= LINK_KEYS, name
    root = [
        n
        for n in urdf_links
        if n not in {j.find("child").get("link") for j in m.root.findall("joint")}
    ]
    n_flex = 0
    for name, l in urdf_links.items():
        ov = spec.get("links", {}).get(name, {})
        inertial = l.find("inertial")
        flexible = ov.get("flexible", d["flexible"]) and inertial is not None and name not in root
        if inertial is None:  # massless frames (tcp) are not bodies
            assert name == "tcp" or not ov, name
            continue
        if not flexible:
            assert ov.get("flexible") is False, f"{name}: rigid links say flexible = false"
            continue
        n_flex += 1
        mat = spec["materials"][ov.get("material", d["material"])]
        sec = ov.get("section", d["section"])
        D, t = sec["outer_diameter"], sec["thickness"]
        ends = beam_ends(m, name)
        assert len(ends) == 1, (name, ends)  # one straight tube from the link origin along +x
        L = ends[0][0]
        np.testing.assert_array_equal(ends[0][1:], [0, 0])
        ro, ri = D / 2, D / 2 - t
        mass = mat["rho"] * np.pi * (ro**2 - ri**2) * L
        # the generator's own evaluation order: a few roundings, amplified by the cancellation
        # in ro^2 - ri^2 ((ro^2 + ri^2) / (ro^2 - ri^2) < 20 for these tubes): < 1e-13
        assert float(inertial.find("mass").get("value")) == pytest.approx(mass, rel=1e-12, abs=0), (
            name
        )
        np.testing.assert_allclose(
            floats(inertial.find("origin").get("xyz")), [L / 2, 0, 0], rtol=ULPS, atol=0
        )
        I = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        ia, it = mass * (ro**2 + ri**2) / 2, mass * (3 * (ro**2 + ri**2) + L**2) / 12
        np.testing.assert_allclose(
            [I["ixx"], I["iyy"], I["izz"], I["ixy"], I["ixz"], I["iyz"]],
            [ia, it, it, 0, 0, 0],
            rtol=1e-12,  # as the mass; the products of inertia are written as exact zeros
            atol=0,
            err_msg=name,
        )
        cyl = l.find("collision/geometry/cylinder")
        assert float(cyl.get("radius")) == pytest.approx(ro, rel=ULPS, abs=0)
        assert float(cyl.get("length")) == pytest.approx(L, rel=ULPS, abs=0)
    assert (
        n_flex
        >= {"schoenflies_3t1r": 16, "five_bar": 4, "delta": 9, "schoenflies_3t1r_pinwheel": 16}[
            m.stem
        ]
    )
