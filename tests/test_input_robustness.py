"""Bad or unusual input gets a clear error (or is handled correctly), never a silent wrong number.

Each test here failed before its fix: open loops at a given q, massless models, models without
degrees of freedom, the ``[joints] default`` rule on PKMs and loop joints.
"""

import warnings
from pathlib import Path

import numpy as np
import pytest
from tolerances import w2_roundoff

import pkm_pin as pp
from pkm_pin.spec.elastic import ElasticSpec, JointSpec, LinkSpec, PointMass
from pkm_pin.spec.materials import Material
from pkm_pin.spec.sections import Tube
from pkm_pin.spec.toml_io import spec_from_toml_string, spec_to_toml_string
from pkm_pin.sweep.workspace import home_target

joint_spec = ElasticSpec.joint  # the JointSpec rule: joint_spec(spec, name, ...)

MASSLESS = Material(E=7e10, G=2.6e10, rho=0.0)


@pytest.fixture(scope="module")
def ur5():
    return pp.load_robot("ur5", geometry=False)


@pytest.fixture(scope="module")
def five_bar():
    return pp.load_robot("five_bar", geometry=False)


def test_open_loops_are_refused_naming_the_loop_joint(five_bar):
    layout = pp.build_layout(five_bar, pp.resolve_spec(five_bar))
    q = np.array(five_bar.q0)
    q[0] += 0.3
    with pytest.raises(pp.KinematicsError, match=r"loop joint 'tip_joint' misses by 9\.\d+e-02"):
        pp.build_model(layout, q)
    pp.build_model(layout, five_bar.q0)  # closed: fine
    # the check is the caller's to skip when a solver has just closed the loops: the same q
    # then builds (the map's cells pass False after their IKP)
    assert pp.build_model(layout, q, check_closure=False).n_dofs > 0


def test_map_cells_skip_the_closure_check_only_after_the_ikp_closed_them(monkeypatch):
    """The map's cells do not check the closure twice, and its result is unchanged."""
    from pkm_pin.sweep import workspace

    robot = pp.load_robot("five_bar", geometry=False)
    layout = pp.build_layout(robot, pp.resolve_spec(robot))
    seen = []

    def checking(*args, **kwargs):  # the reference: every cell checked
        return pp.build_model(*args, **{**kwargs, "check_closure": True})

    def spy(*args, **kwargs):
        seen.append(kwargs["check_closure"])
        return pp.build_model(*args, **kwargs)

    monkeypatch.setattr(workspace, "build_model", checking)
    ref = pp.frequency_map(layout, step=0.05)
    monkeypatch.setattr(workspace, "build_model", spy)
    fm = pp.frequency_map(layout, step=0.05)
    assert seen and not any(seen)
    np.testing.assert_array_equal(fm.reachable, ref.reachable)
    np.testing.assert_array_equal(fm.frequencies, ref.frequencies)


def test_a_model_without_mass_has_no_modes(ur5):
    spec = ElasticSpec(
        defaults=LinkSpec(material=MASSLESS, section=Tube(0.06, 0.004)),
        links={"wrist_3_link": {"tip": "tool0"}},
    )
    model = pp.build_model(pp.build_layout(ur5, spec))
    with pytest.raises(pp.SpecError, match="no mass"):
        pp.compute_modes(model, 3)
    # statics need no mass: a massless frame still deflects
    d = pp.static_deflection(model, [("tool0", [0, 0, -100, 0, 0, 0])])
    assert d.displacement("tool0")[2] < 0


def test_massless_directions_are_left_out_not_returned_as_nan(ur5):
    spec = ElasticSpec(
        defaults=LinkSpec(material=MASSLESS, section=Tube(0.06, 0.004)),
        links={"wrist_3_link": {"tip": "tool0"}},
        masses=(PointMass("tool0", 1.0, (1e-3, 1e-3, 1e-3)),),
    )
    model = pp.build_model(pp.build_layout(ur5, spec))
    with pytest.warns(UserWarning, match="only 6 of the 10 requested modes"):
        modes = pp.compute_modes(model, 10)
    f = modes.frequencies_hz
    assert f.size == 6 and np.all(np.isfinite(f)) and np.all(np.diff(f) > 0)  # >= 8 % apart
    # residuals and M-orthonormality of a backward-stable solve: of the size of its backward
    # error w2_roundoff (<= 2e-7 here; measured 1e-10)
    bound = float(w2_roundoff(modes).max())
    assert modes.check(bound) <= bound


def test_a_model_without_degrees_of_freedom_is_refused(ur5):
    model = pp.build_model(pp.build_layout(ur5, ElasticSpec(defaults=LinkSpec(flexible=False))))
    assert model.n_dofs == 0
    for call in (
        lambda: pp.static_deflection(model, [("tool0", [0, 0, 1, 0, 0, 0])]),
        lambda: pp.cartesian_compliance(model, "tool0"),
        lambda: pp.compute_modes(model),
    ):
        with pytest.raises(pp.SpecError, match="no degrees of freedom"):
            call()


def test_joint_default_rule_covers_pkm_and_loop_joints(five_bar):
    actuated = five_bar.actuated
    loop = five_bar.loops[0].name
    passive = [n for n in five_bar.movable_joint_names() if n not in actuated][0]
    unset = ElasticSpec()
    assert joint_spec(unset, actuated[0], actuated=actuated).state == "locked"
    assert joint_spec(unset, passive, actuated=actuated).state == "passive"
    assert joint_spec(unset, loop, actuated=actuated, loop=True).state == "passive"
    assert joint_spec(unset, "shoulder_lift_joint").state == "locked"  # a serial arm's joint
    elastic = ElasticSpec(joint_default=JointSpec("elastic", 3e4))
    for name, loop_joint in ((passive, False), (loop, True)):  # default covers both kinds
        js = joint_spec(elastic, name, actuated=actuated, loop=loop_joint)
        assert js == JointSpec("elastic", (3e4,))
    assert joint_spec(elastic, actuated[0], actuated=actuated).state == "locked"
    act = ElasticSpec(actuated_default=JointSpec("elastic", 2e4))
    assert joint_spec(act, actuated[0], actuated=actuated) == JointSpec("elastic", (2e4,))
    # and in the model: an elastic default makes the five-bar's passive and loop joints springs
    shipped = pp.resolve_spec(five_bar)
    spec = ElasticSpec(defaults=shipped.defaults, joint_default=JointSpec("elastic", 3e4))
    layout = pp.build_layout(five_bar, spec)
    springs = {c.name for c in layout.connections if c.stiffness is not None}
    assert loop in springs and any(passive in n for n in springs)
    assert not any(a in n for a in actuated for n in springs)


def test_joint_default_and_actuated_in_toml():
    text = '[joints]\ndefault = "passive"\nactuated = { state = "elastic", stiffness = 2e4 }\n'
    spec = spec_from_toml_string(text)
    assert spec.joint_default == JointSpec("passive")
    assert spec.actuated_default == JointSpec("elastic", (2e4,))
    again = spec_from_toml_string(spec_to_toml_string(spec))
    assert again == spec
    assert spec_from_toml_string("").joint_default is None
    with pytest.raises(pp.SpecError, match="actuated"):
        spec_from_toml_string("[joints]\nactuated = 3\n")


def test_no_warning_for_a_regular_model(ur5):
    model = pp.elastic_model("ur5")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert pp.compute_modes(model, 6).frequencies_hz.size == 6


@pytest.fixture(scope="module")
def five_bar_layout(five_bar):
    return pp.build_layout(five_bar, pp.resolve_spec(five_bar))


def test_map_refuses_a_scheduler_without_dask_and_a_bad_address_fast(five_bar_layout):
    with pytest.raises(pp.OptionError, match="goes with executor='dask'"):
        pp.frequency_map(five_bar_layout, step=0.1, scheduler="tcp://127.0.0.1:8786")
    with pytest.raises(pp.OptionError, match="not an address"):
        pp.frequency_map(five_bar_layout, step=0.1, executor="dask", scheduler="nonsense")


def test_map_start_configuration_is_checked(five_bar_layout):
    with pytest.raises(pp.OptionError, match="q0 must be 4 finite numbers"):
        pp.frequency_map(five_bar_layout, step=0.1, q0=[1.0, 2.0], progress=False)


def test_cut_map_bounds_are_said(five_bar):
    from pkm_pin.sweep.workspace import estimate_bounds

    with pytest.warns(UserWarning, match=r"cut at 2 cells"):
        estimate_bounds(five_bar, 0.01, max_cells=2)


def test_map_plot_draws_every_layer_or_says_which_not(tmp_path):
    from pkm_pin.output.map_plots import plot_frequency_map

    robot = pp.load_robot("delta", geometry=False)
    layout = pp.build_layout(robot, pp.resolve_spec(robot))
    home = home_target(robot)
    bounds = {d: (home[i] - 0.06, home[i] + 0.06) for i, d in enumerate("xyz")}
    fmap = pp.frequency_map(layout, step=0.04, bounds=bounds, progress=False)
    nz = fmap.shape[2]
    fig = plot_frequency_map(fmap)
    drawn = [ax for ax in fig.axes if ax.get_title().startswith("z =")]
    assert len(drawn) == nz == 3
    fig = plot_frequency_map(fmap, max_layers=2)
    assert "1 of 3 z layers not drawn" in fig._suptitle.get_text()


LINK = (
    '<link name="{n}"><inertial><origin xyz="{o}"/><mass value="{m}"/>'
    '<inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>'
)
JOINT = (
    '<joint name="{n}" type="revolute"><parent link="{p}"/><child link="{c}"/>'
    '<axis xyz="{a}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
)


def _urdf(tmp_path, links, joints, name="bad"):
    path = tmp_path / f"{name}.urdf"
    path.write_text(f'<robot name="{name}">' + "".join(links) + "".join(joints) + "</robot>")
    return path


@pytest.mark.parametrize(
    "links, joints, message",
    [
        (["a", "b"], [("j1", "a", "b"), ("j2", "b", "a")], "cycle a -> b -> a"),
        (["a", "b", "c"], [("j1", "a", "c"), ("j2", "b", "c")], "two parent joints"),
        (["a", "b"], [("j1", "a", "zz")], "child link 'zz' is not a link"),
        (["a", "b"], [("j1", "a", "b", "0 0 0")], "axis '0 0 0' has zero length"),
        ([("a", "nan"), "b"], [("j1", "a", "b")], "link 'a': mass"),
        ([("a", "-1"), "b"], [("j1", "a", "b")], "negative mass"),
        ([("a", "1", "0 0 0", 'ixx="1"'), "b"], [("j1", "a", "b")], "misses ixy"),
        ([("a", "1", "0 nan 0"), "b"], [("j1", "a", "b")], "inertial origin xyz"),
        (["a", "a"], [], "used twice"),
    ],
)
def test_urdf_problems_are_named_before_pinocchio(tmp_path, links, joints, message):
    def link(spec):
        if isinstance(spec, str):
            return LINK.format(n=spec, m="1", o="0 0 0")
        n, m, o, inertia = (*spec, *("1", "0 0 0", None)[len(spec) - 1 :])
        text = LINK.format(n=n, m=m, o=o)
        if inertia is not None:  # an incomplete <inertia>
            text = text.replace(
                text[text.index("<inertia ") : text.index("/></inertial>")], f"<inertia {inertia}"
            )
        return text

    def joint(spec):
        n, p, c, a = (spec + ("0 0 1",))[:4]
        return JOINT.format(n=n, p=p, c=c, a=a)

    path = _urdf(tmp_path, [link(s) for s in links], [joint(s) for s in joints])
    with pytest.raises(pp.UrdfError, match=message):
        pp.load_robot(path, geometry=False)


def test_too_deep_chains_are_refused_before_pinocchio(tmp_path):
    from pkm_pin.robot.urdf_check import MAX_DEPTH

    n = MAX_DEPTH + 2
    links = [LINK.format(n=f"l{i}", m=1, o="0 0 0") for i in range(n)]
    joints = [JOINT.format(n=f"j{i}", p=f"l{i}", c=f"l{i + 1}", a="0 0 1") for i in range(n - 1)]
    with pytest.raises(pp.UrdfError, match=f"deeper than {MAX_DEPTH}"):
        pp.load_robot(_urdf(tmp_path, links, joints), geometry=False)


def test_single_link_hint_only_when_it_applies(tmp_path):
    one = _urdf(tmp_path, [LINK.format(n="a", m=1, o="0 0 0")], [], "one")
    robot = pp.load_robot(one, geometry=False)  # pinocchio accepts it: no error, no hint
    assert robot.model.nq == 0


def test_tracked_reports_regenerate_identically(tmp_path, five_bar_layout):
    """A rerun of a map gives the same bytes (the case-study report writes the same npz), and
    the case-study script puts no run time into its tracked report."""
    paths = []
    for k in range(2):
        fmap = pp.frequency_map(five_bar_layout, step=0.08, progress=False)
        paths.append(tmp_path / f"map{k}.npz")
        fmap.save_npz(paths[-1])
    a, b = np.load(paths[0]), np.load(paths[1])
    assert a.files == b.files
    for key in a.files:
        assert np.array_equal(a[key], b[key], equal_nan=a[key].dtype.kind == "f"), key
    script = pp.robot.registry.shipped_dir().parent / "validation/cammarata_case_study.py"
    assert "perf_counter" not in script.read_text()


def _short_beam_urdf(tmp_path, stub=1e-4, mass=1.0, arm_mass=1.0):
    links = [
        '<link name="base"/>',
        LINK.format(n="arm", m=arm_mass, o="0.25 0 0"),
        LINK.format(n="hand", m=mass, o="0 0 0"),
    ]
    joints = [
        JOINT.format(n="j1", p="base", c="arm", a="0 0 1"),
        JOINT.format(n="j2", p="arm", c="hand", a="0 0 1").replace(
            "<axis", '<origin xyz="0.5 0 0"/><axis'
        ),
        '<joint name="stub" type="fixed"><parent link="hand"/><child link="tip"/>'
        f'<origin xyz="{stub} 0 0"/></joint>',
    ]
    return _urdf(tmp_path, links + ['<link name="tip"/>'], joints, "short")


def test_short_segments_are_rigid_offsets_or_refused_when_explicit(tmp_path):
    robot = pp.load_robot(_short_beam_urdf(tmp_path), geometry=False)
    tube = LinkSpec(section=Tube(0.04, 0.004), elements=2)
    spec = ElasticSpec(defaults=tube, links={"hand": {"tip": "tip"}})
    with pytest.warns(UserWarning, match=r"'hand' has a 0.1 mm segment under a 40 mm section"):
        layout = pp.build_layout(robot, spec)
    assert layout.body("hand").kind == "rigid"  # its only segment: a rigid body, not a beam
    modes = pp.compute_modes(pp.build_model(layout), 6)
    assert modes.n_zero == 0 and np.all(np.diff(modes.frequencies_hz) >= 0)
    explicit = ElasticSpec(defaults=tube, links={"hand": {"tip": "tip", "flexible": True}})
    with pytest.raises(pp.GeometryError, match="not an Euler-Bernoulli beam"):
        pp.build_layout(robot, explicit)


@pytest.mark.parametrize("arm_mass", [1e-3, 1e-12])
def test_a_small_mass_is_a_body_a_placeholder_mass_a_frame(tmp_path, arm_mass):
    """A 1 g link between two movable joints is a body (here a beam); a placeholder mass
    (<= MASSLESS_KG, 1e-9 kg: URDFs write 1e-9 or 1e-12 kg for massless links) makes it a
    massless intermediate whose two joints merge, as the default spec treats it too."""
    path = _short_beam_urdf(tmp_path, stub=0.2, arm_mass=arm_mass)
    robot = pp.load_robot(path, geometry=False)
    spec = ElasticSpec(defaults=LinkSpec(section=Tube(0.04, 0.004)), links={"hand": {"tip": "tip"}})
    layout = pp.build_layout(robot, spec)
    names = {c.name for c in layout.connections}
    if arm_mass > 1e-9:
        assert layout.body("arm").name == "arm" and layout.body("arm").kind == "flexible"
        assert names >= {"j1", "j2"}  # not one composite j1+j2
    else:
        assert "arm" not in {b.name for b in layout.bodies} and "j1+j2" in names


def test_floating_base_is_the_same_by_name_and_by_path_and_can_be_chosen():
    from pkm_pin.robot.registry import ERD_ROBOTS, robots_dir

    by_name = pp.load_robot("talos", geometry=False)
    by_path = pp.load_robot(robots_dir() / ERD_ROBOTS["talos"].urdf, geometry=False)
    assert by_name.free_flyer and by_path.free_flyer and by_path.name == "talos"
    np.testing.assert_array_equal(by_name.q0, by_path.q0)
    fixed = pp.load_robot("talos", geometry=False, base="fixed")
    assert not fixed.free_flyer and fixed.model.nq == by_name.model.nq - 7
    free = pp.load_robot("ur5", geometry=False, base="free")
    assert free.free_flyer and free.model.nv == 12
    with pytest.raises(pp.OptionError, match="base must be"):
        pp.load_robot("ur5", geometry=False, base="floating")


def test_cli_says_a_floating_base(capsys):
    from pkm_pin.cli import main

    assert main(["modes", "talos", "--count", "7", "--json"]) == 0
    captured = capsys.readouterr()
    assert "floating base" in captured.err and "--base fixed" in captured.err
    import json

    assert json.loads(captured.out)["n_zero"] == 6
    assert main(["modes", "talos", "--count", "7", "--base", "fixed", "--json"]) == 0
    captured = capsys.readouterr()
    assert "floating base" not in captured.err and json.loads(captured.out)["n_zero"] == 0


def test_modes_and_static_flag_a_near_singular_pose_as_the_map_does(five_bar_layout, capsys):
    """The five-bar with its tcp 0.3 mm above the base line (folded flat at 0): f1 = 2.1 Hz
    against 140 Hz at home, the map's near-singular criterion; modes and static say so."""
    import json

    from pkm_pin.cli import main
    from pkm_pin.sweep.workspace import near_singular

    robot, q = five_bar_layout.robot, five_bar_layout.robot.q0
    for y in (0.2, 0.1, 0.03, 0.01, 0.003, 0.001, 3e-4):  # continuation towards the fold
        q = pp.solve_ik(robot, [0.0, y], q0=q).q
    f1 = pp.compute_modes(pp.build_model(five_bar_layout, q), 1).frequencies_hz[0]
    flag, f_home = near_singular(five_bar_layout, f1)
    assert flag and 0 < f1 < 0.05 * f_home  # physics: 0.015 of f_home 3e-4 m from the fold
    qs = " ".join(repr(float(v)) for v in q)
    assert main(["modes", "five_bar", "--q", qs, "--count", "2", "--json"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["near_singular"] is True and "near-singular pose" in out.err
    wrench = ["--frame", "tcp", "--wrench", "1 0 0 0 0 0", "--json"]
    assert main(["static", "five_bar", "--q", qs, *wrench]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["near_singular"] is True and "near-singular pose" in out.err
    assert main(["modes", "five_bar", "--count", "2", "--json"]) == 0  # home: regular
    assert json.loads(capsys.readouterr().out)["near_singular"] is False


def test_a_mechanism_error_names_the_free_joints(ur5):
    spec = ElasticSpec(
        defaults=LinkSpec(flexible=False), joints={"elbow_joint": JointSpec("passive")}
    )
    model = pp.build_model(pp.build_layout(ur5, spec), condensation="none")
    with pytest.raises(pp.MechanismError, match="free at joint\\(s\\) elbow_joint") as info:
        pp.static_deflection(model, [("tool0", [0, 0, -1, 0, 0, 0])])
    assert info.value.shapes.shape[1] == 1


def test_work_beyond_the_machine_is_refused_up_front_with_the_estimate(ur5, five_bar_layout):
    spec = ElasticSpec(
        defaults=LinkSpec(section=Tube(0.06, 0.004), elements=10**9),
        links={"wrist_3_link": {"tip": "tool0"}},
    )
    with pytest.raises(pp.OptionError, match=r"would need about [0-9.e+]+ GiB.*fewer elements"):
        pp.build_layout(ur5, spec)
    with pytest.raises(pp.OptionError, match=r"a map of 300000000000 cells"):
        pp.frequency_map(five_bar_layout, step=1e-6, bounds={"x": (-0.3, 0.3), "y": (0, 0.5)})


@pytest.mark.parametrize(
    "inertia, problem",
    [
        ('ixx="1e-3" iyy="1e-3" izz="-1e-3" ixy="0"', "not positive semi-definite"),
        ('ixx="1e-3" iyy="1e-3" izz="5e-3" ixy="0"', "triangle inequality"),
        ('ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="2e-3"', "not positive semi-definite"),
    ],
)
def test_unphysical_urdf_inertias_of_bodies_are_refused_naming_the_link(tmp_path, inertia, problem):
    full = f'{inertia} ixz="0" iyz="0"'
    link = f'<link name="hand"><inertial><mass value="1"/><inertia {full}/></inertial></link>'
    urdf = _urdf(
        tmp_path,
        ['<link name="base"/>', link],
        [JOINT.format(n="j1", p="base", c="hand", a="0 0 1")],
    )
    robot = pp.load_robot(urdf, geometry=False)
    with pytest.raises(pp.UrdfError, match=f"link 'hand'.*not physical.*{problem}"):
        pp.build_layout(robot, ElasticSpec(defaults=LinkSpec(flexible=False)))


def test_point_mass_inertias_obey_the_triangle_inequality():
    PointMass("tool0", 1.0, (1e-3, 1e-3, 2e-3))  # a flat disc: on the bound, accepted
    PointMass("tool0", 1.0, (0.0, 0.0, 0.0))  # a point
    with pytest.raises(pp.SpecError, match="triangle inequality"):
        PointMass("tool0", 1.0, (1e-3, 1e-3, 3e-3))


def test_near_rigid_links_next_to_soft_springs_are_refused_not_reported_as_zeros(ur5):
    """E = 2e17 next to 2e3 N m/rad springs: the soft modes are beyond double precision and came
    out as six zero modes, silently; now refused naming the stiffness ratio. A real E works."""
    q = [0, -1.2, 1.5, 0, 0.7, 0]

    def spec(E):
        material = Material(E=E, G=E / 2.6, rho=2700.0)
        return ElasticSpec(
            defaults=LinkSpec(material=material, section=Tube(0.06, 0.004), mass="urdf"),
            links={"wrist_3_link": {"tip": "tool0"}},
            joint_default=JointSpec("elastic", 2e3),
        )

    hard = pp.build_model(pp.build_layout(ur5, spec(2e17)), q)
    with pytest.raises(pp.SpecError, match=r"stiffnesses span a ratio of 1\.\de\+12"):
        pp.compute_modes(hard, 8)
    modes = pp.compute_modes(pp.build_model(pp.build_layout(ur5, spec(7e10)), q), 8)
    # physics: the 2e3 N m/rad springs with the arm's inertia put f1 at 4.8 Hz
    assert modes.n_zero == 0 and 4 < modes.frequencies_hz[0] < 6


def test_a_late_write_failure_keeps_the_results(tmp_path, capsys, monkeypatch):
    """The output folder is checked before the work; if writing still fails at the end (disk
    full, folder removed), the file is written to the temporary folder and stderr says so."""
    import json

    from pkm_pin.analysis.response import Response
    from pkm_pin.cli import main

    real = Response.save_csv
    calls = []

    def flaky(self, path):
        calls.append(path)
        if len(calls) == 1:
            raise OSError(28, "No space left on device")
        return real(self, path)

    monkeypatch.setattr(Response, "save_csv", flaky)
    out = tmp_path / "m.csv"
    args = [
        "dynamics",
        "ur5",
        "--from",
        "0 -1.2 1.5 0 0.7 0",
        "--to",
        "0.2 -1.1 1.4 0 0.7 0",
        "--duration",
        "0.05",
        "--settle",
        "0",
        "--dt",
        "0.01",
        "--frame",
        "tool0",
        "--csv",
        str(out),
        "--json",
    ]
    assert main(args) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    written = Path(data["files"][0])
    assert written != out and written.is_file() and written.read_text().startswith("t,")
    assert "could not write --csv" in captured.err and str(written) in captured.err
    with pytest.raises(SystemExit):
        raise SystemExit(
            main(
                [
                    "dynamics",
                    "ur5",
                    "--csv",
                    str(tmp_path / "no/such/m.csv"),
                    "--from",
                    "0 -1.2 1.5 0 0.7 0",
                    "--to",
                    "0 -1.1 1.5 0 0.7 0",
                    "--frame",
                    "tool0",
                ]
            )
        )
    assert "does not exist" in capsys.readouterr().err


def test_ik_on_a_robot_without_a_task_says_what_ik_needs(capsys):
    from pkm_pin.cli import main

    assert main(["ik", "ur5", "--pose", "0 0 0"]) == 2
    err = capsys.readouterr().err
    assert "declares no task" in err and "closed-loop IKP" in err and "workspace map" not in err


def test_the_same_loop_closed_twice_is_refused_naming_both(five_bar, tmp_path):
    from pkm_pin.robot.loops import LoopJoint

    lj = five_bar.loops[0]
    twin = LoopJoint("twin", lj.link_b, lj.link_a, lj.placement_b, lj.placement_a, lj.type, lj.axis)
    with pytest.raises(pp.UrdfError, match=f"'{lj.name}' and 'twin' close the same loop twice"):
        pp.build_layout(five_bar, pp.resolve_spec(five_bar), loops=[lj, twin])
    text = five_bar.urdf_path.read_text()
    start = text.index("<pkm:loop_joint")
    end = text.index("</pkm:loop_joint>", start) + len("</pkm:loop_joint>")
    block = text[start:end]
    doubled = text[:end] + block.replace(f'name="{lj.name}"', 'name="twin"') + text[end:]
    path = tmp_path / "five_bar_twice.urdf"
    path.write_text(doubled)
    with pytest.raises(pp.UrdfError, match="close the same loop twice"):
        pp.load_robot(path, geometry=False)


def test_a_negligible_link_with_an_unphysical_inertia_is_corrected_with_a_warning(tmp_path):
    """1e-6 kg dummy links with moments [0, 0, 3e-6] (quadruped bases in example-robot-data) do
    not stop a model: the nearest physical inertia is used, and the warning names the link."""
    bad = (
        '<link name="dummy"><inertial><mass value="1e-6"/><inertia ixx="0" ixy="0" '
        'ixz="0" iyy="0" iyz="0" izz="3e-6"/></inertial></link>'
    )
    heavy = LINK.format(n="arm", m=5, o="0 0 0")
    joints = [
        JOINT.format(n="j1", p="base", c="dummy", a="0 0 1"),
        JOINT.format(n="j2", p="dummy", c="arm", a="0 1 0"),
    ]
    path = _urdf(tmp_path, ['<link name="base"/>', bad, heavy], joints, "dummy")
    robot = pp.load_robot(path, geometry=False)
    spec = ElasticSpec(defaults=LinkSpec(flexible=False), joint_default=JointSpec("elastic", 1e3))
    with pytest.warns(UserWarning, match="link 'dummy'.*negligible link.*nearest physical"):
        layout = pp.build_layout(robot, spec)
    assert pp.compute_modes(pp.build_model(layout), 2).n_zero == 0


def test_meshes_cannot_climb_out_and_bad_ones_are_one_line(tmp_path, capsys):
    """``package://../..`` is refused unread (the robot loads with a missing-mesh warning);
    a mesh that is no mesh (a text file) is one error line naming it."""
    from pkm_pin.cli import main

    link = """<robot name="m"><link name="base"/>
<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
<link name="arm"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
<inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-2" iyz="0" izz="1e-2"/></inertial>
<visual><geometry><mesh filename="{mesh}"/></geometry></visual></link>
<joint name="t" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.4 0 0"/>
</joint><link name="tip"/></robot>"""
    secret = tmp_path / "secret.stl"
    secret.write_text("TOP SECRET\n")
    robot_dir = tmp_path / "robot"
    robot_dir.mkdir()
    climb = robot_dir / "climb.urdf"
    climb.write_text(link.format(mesh="package://pkg/../../secret.stl"))
    assert main(["modes", str(climb), "--count", "2"]) == 0  # sized without the mesh
    assert "climbs out of its package folder" in capsys.readouterr().err
    (robot_dir / "notes.stl").write_text("not a mesh\n")
    bad = robot_dir / "bad.urdf"
    bad.write_text(link.format(mesh="notes.stl"))
    assert main(["animate", str(bad), "--html", str(tmp_path / "page.html")]) == 2  # reads it
    err = capsys.readouterr().err.strip().splitlines()
    assert len([ln for ln in err if "error" in ln]) == 1 and "notes.stl" in err[-1]
    assert "TOP SECRET" not in "".join(err)
