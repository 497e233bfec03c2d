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
