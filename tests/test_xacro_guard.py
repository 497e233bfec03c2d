"""A robot description cannot run code or read files it has no business reading: a xacro
file's expressions must be arithmetic and what it reads must lie in its folder or the package
folders, unless trust_xacro=True (--trust-xacro)."""

import pytest

import pkm_pin as pp
from pkm_pin.cli import main

pytest.importorskip("xacro")

HEAD = '<?xml version="1.0"?>\n<robot name="evil" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
BODY = """  <link name="base"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <link name="arm"><inertial><origin xyz="{x} 0 0"/><mass value="1"/>
    <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
</robot>
"""


def write(tmp_path, x, extra=""):
    path = tmp_path / "evil.urdf.xacro"
    path.write_text(HEAD + extra + BODY.format(x=x), encoding="utf-8")
    return path


def test_arithmetic_expands(tmp_path):
    path = write(tmp_path, "${0.5 * 2 / 4 + radians(0)}")
    assert pp.load_robot(path, geometry=False).name == "evil"


@pytest.mark.parametrize(
    "x",
    [
        "${__import__('os').system('touch PWNED')}",
        "${open('/etc/passwd').read()}",
        "${(1).__class__}",
        "$(eval __import__('os').getcwd())",
    ],
)
def test_code_is_refused_and_nothing_runs(tmp_path, monkeypatch, x, capsys):
    monkeypatch.chdir(tmp_path)
    path = write(tmp_path, x)
    with pytest.raises(pp.UrdfError, match="trust_xacro=True"):
        pp.load_robot(path, geometry=False)
    assert main(["modes", str(path)]) == 2
    assert "--trust-xacro" in capsys.readouterr().err
    assert not (tmp_path / "PWNED").exists()


def test_reading_outside_the_folders_is_refused_without_echo(tmp_path, capsys):
    secret = tmp_path / "secret.yaml"  # beside the robot's folder, not in it
    secret.write_text("password: hunter2\n", encoding="utf-8")
    sub = tmp_path / "robot"
    sub.mkdir()
    path = write(sub, "${load_yaml('../secret.yaml')['password']}")
    with pytest.raises(pp.UrdfError, match="outside the robot's folder"):
        pp.load_robot(path, geometry=False)
    assert main(["modes", str(path)]) == 2
    assert "hunter2" not in capsys.readouterr().err


def test_trust_runs_it_as_xacro_does(tmp_path):
    path = write(tmp_path, "${str(0.25)}")
    assert pp.load_robot(path, geometry=False, trust_xacro=True).name == "evil"


# ---------------------------------------------------------------- round 2: the sandbox
# what the static check cannot see: names rebound by properties, strings built at run time,
# computed include names, substitutions, unbounded work; the sandbox evaluates every
# expression itself (pkm_pin.robot.safe_expr), never with Python's eval
RCE = """  <xacro:property name="u" value="${'_' * 2}"/>
  <xacro:property name="abs" value="${python['type']}"/>
  <xacro:property name="len" value="${python['vars']}"/>
"""


@pytest.mark.parametrize(
    "extra, x, words",
    [
        (RCE, "${abs}", "a value of type type"),
        ("", "${python['type'](1)}", "trust_xacro=True"),
        ("", "${load_yaml('/etc/pass' 'wd')['root']}", "outside the robot's folder"),
        (
            '  <xacro:property name="d" value="/etc"/>\n'
            '  <xacro:include filename="${d}/passwd"/>\n',
            "0.5",
            "outside the robot's folder",
        ),
        ("", "$(env SECRET_OF_THE_TEST)", "$(env ...) is refused"),
        ("", "$(optenv SECRET_OF_THE_TEST x)", "$(optenv ...) is refused"),
        ("", "${9**9**9}", "a power of more than"),
        ("", "${'a' * 10**10}", "a repetition of more than"),
        ("", "${[1] * 10**9}", "a repetition of more than"),
        ("", "${factorial(10**7)}", "not arithmetic"),
        ("", "${(2**4096) * (2**4096) * (2**4096) * (2**4096) * (2**4096)}", "bits"),
    ],
)
def test_the_sandbox_refuses_what_the_check_cannot_see(
    tmp_path, monkeypatch, capsys, extra, x, words
):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SECRET_OF_THE_TEST", "hunter2")
    path = write(tmp_path, x, extra)
    with pytest.raises(pp.UrdfError, match="trust_xacro=True|outside|bits"):
        pp.load_robot(path, geometry=False)
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    last = err.strip().splitlines()[-1]
    assert words in last and "Traceback" not in err
    assert "hunter2" not in err and "root:x:0" not in err


def test_fifos_and_macro_blowups_are_refused_not_waited_for(tmp_path, capsys):
    import os

    os.mkfifo(tmp_path / "pipe.yaml")
    path = write(tmp_path, "${load_yaml('pipe.yaml')['a']}")
    assert main(["modes", str(path)]) == 2
    assert "not a regular file" in capsys.readouterr().err.strip().splitlines()[-1]
    # each macro calls the one below twice: 2^40 expansions
    macros = (
        "".join(
            f'  <xacro:macro name="m{k}"><xacro:m{k + 1}/><xacro:m{k + 1}/></xacro:macro>\n'
            for k in range(40)
        )
        + '  <xacro:macro name="m40"><link name="x"/></xacro:macro>\n  <xacro:m0/>\n'
    )
    path = write(tmp_path, "0.5", macros)
    assert main(["modes", str(path)]) == 2
    assert "macro expansions" in capsys.readouterr().err.strip().splitlines()[-1]
    bad = tmp_path / "broken.urdf.xacro"
    bad.write_text(HEAD + "<link name='a'>", encoding="utf-8")
    assert main(["modes", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "xacro cannot process" in err and "line 3" in err and "Traceback" not in err


def test_the_sandbox_keeps_what_robots_use(tmp_path):
    """Properties (also named like constants), math, YAML read in dotted form, $(arg), $(find
    PKG) from a package folder, xacro:if, a macro, the math namespace."""
    pkg = tmp_path / "pkgs" / "arm_description"
    pkg.mkdir(parents=True)
    (pkg / "dims.yaml").write_text("arm:\n  length: 0.5\n", encoding="utf-8")
    extra = """  <xacro:arg name="scale" default="2"/>
  <xacro:property name="e" value="0.25"/>
  <xacro:property name="cfg" value="${xacro.load_yaml('$(find arm_description)/dims.yaml')}"/>
  <xacro:macro name="half" params="v"><xacro:property name="h" value="${v / 2}"/></xacro:macro>
  <xacro:if value="${e == 0.25 and math.pi > 3}"><link name="extra"/>
    <joint name="jx" type="fixed"><parent link="arm"/><child link="extra"/></joint></xacro:if>
"""
    x = "${cfg.arm.length * e * float('$(arg scale)') + sin(0) + radians(0) + abs(-0.0)}"
    path = write(tmp_path, x, extra)
    robot = pp.load_robot(path, geometry=False, package_dirs=[str(tmp_path / "pkgs")])
    assert robot.name == "evil" and "extra" in [f.name for f in robot.model.frames]
    inertia = robot.model.inertias[robot.model.getJointId("j")]
    assert inertia.lever[0] == 0.5 * 0.25 * 2.0


def test_a_rebound_name_calls_the_real_function(tmp_path, monkeypatch):
    """``abs`` rebound to ``type`` by a property: a call by that name still calls ``abs``."""
    monkeypatch.chdir(tmp_path)
    path = write(tmp_path, "${abs(-0.5)}", RCE)
    robot = pp.load_robot(path, geometry=False)
    assert robot.model.inertias[robot.model.getJointId("j")].lever[0] == 0.5
