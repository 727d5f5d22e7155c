"""The robot-log selection: one typed value, parsed once, the command line's options its fields."""

from __future__ import annotations

import math

import pytest

from rotframes.cli import build_parser
from rotframes.errors import ParameterError
from rotframes.formats.selection import Selection


def test_the_command_line_options_are_the_selection_fields() -> None:
    """Every subcommand that takes a robot log offers exactly the fields of Selection."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name in ("inspect", "check", "import", "plot", "view"):
        groups = sub.choices[name]._action_groups
        (group,) = [g for g in groups if g.title and g.title.startswith("robot logs")]
        assert {a.dest for a in group._group_actions} == set(Selection.names()), name


def test_parse_text_and_numbers_alike() -> None:
    a = Selection.parse(gravity="0,0,9.5", lever_arm="0.1,0,0", imu_rotation="0,0,0,2",
                        rate="10")
    b = Selection.parse(gravity=(0, 0, 9.5), lever_arm=[0.1, 0, 0], imu_rotation=(0, 0, 0, 1),
                        rate=10)
    assert a == b == Selection(gravity=(0.0, 0.0, 9.5), lever_arm=(0.1, 0.0, 0.0),
                               imu_rotation=(0.0, 0.0, 0.0, 1.0), rate=10.0)
    # roll, pitch, yaw in degrees: a quarter turn about z is (0, 0, sin 45°, cos 45°)
    q = Selection.parse(imu_rotation="0,0,90").imu_rotation
    assert q is not None and math.isclose(q[2], math.sqrt(0.5)) and math.isclose(
        q[3], math.sqrt(0.5))


@pytest.mark.parametrize("options, needle", [
    ({"gravity": "1,2"}, "--gravity"), ({"lever_arm": "1,nan,0"}, "--lever-arm"),
    ({"rate": "0"}, "--rate"), ({"imu_rotation": "0,0,0,0"}, "--imu-rotation"),
    ({"topic": "/odom"}, "unknown selection option"),
])
def test_bad_options_are_one_line(options: dict[str, str], needle: str) -> None:
    with pytest.raises(ParameterError, match=needle):
        Selection.of(options)


def test_of_and_over() -> None:
    sel = Selection(imu="/imu")
    assert Selection.of(sel) is sel and Selection.of(None) == Selection()
    assert Selection.of(sel, pose="/odom") == Selection(pose="/odom", imu="/imu")
    base = Selection(pose="a:b", imu="/imu0", imu_frame="imu")
    assert Selection(pose="/x", imu="/imu1").over(base, keep=("pose",)) == Selection(
        pose="a:b", imu="/imu1", imu_frame="imu")
