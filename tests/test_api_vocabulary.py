"""The public API's vocabulary: the library names its own arguments (the command line its
options), and ``dir(pkm_pin)`` lists what a user may use."""

import pytest

import pkm_pin as pp
from pkm_pin.cli import main
from pkm_pin.design.problem import parse_constraint, parse_objective, parse_vary


def test_dir_lists_the_public_names_only():
    names = dir(pp)
    assert {"modes", "load_robot", "Modes", "analysis", "sweep", "design"} <= set(names)
    assert not {"TYPE_CHECKING", "importlib", "annotations"} & set(names)
    assert set(names) == set(pp.__all__) | set(pp._SUBPACKAGES)


@pytest.mark.parametrize(
    "call, argument",
    [
        (lambda: parse_vary("no range"), "vary"),
        (lambda: parse_vary("a.b=2..1"), "vary"),
        (lambda: parse_constraint("f1=>3"), "subject_to"),
        (lambda: parse_objective("f1"), "minimize"),
    ],
)
def test_library_errors_name_the_keyword_argument(call, argument):
    with pytest.raises(pp.OptionError) as info:
        call()
    assert info.value.argument == argument
    assert str(info.value).startswith(f"{argument} ") and "--" not in str(info.value)


def test_the_command_line_names_its_option(capsys):
    argv = ["optimize", "ur5", "--vary", "links.forearm_link.section.outer_diameter=0.04..0.12"]
    assert main([*argv, "--subject-to", "f1=>3"]) == 2
    err = capsys.readouterr().err
    assert "error: --subject-to 'f1=>3': expected one of" in err, err
