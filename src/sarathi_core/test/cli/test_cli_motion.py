"""``sarathi move / plan / execute / scene`` without a running system: arguments, refusals (exit 2
before anything is sent), the progress display and the path file."""

from __future__ import annotations

import io

import numpy as np
import pytest

from sarathi_core.cli import motion
from sarathi_core.cli.main import USAGE_ERROR, build_parser, main, protect_negative_lists
from sarathi_core.client import types as t


def parse(*argv: str):
    return build_parser().parse_args(protect_negative_lists(list(argv)))


def test_key_points_come_in_command_line_order_with_the_destination_last():
    args = parse(
        "move",
        "--via",
        "-0.2,0.4,-0.3,0,-1.5,0",
        "--via-pose",
        "0.5,0,0.6",
        "--pose",
        "0.4,-0.1,0.5,0,1,0,0",
        "--link",
        "tcp",
        "--scaling",
        "0.5",
    )
    points = motion.key_points_of(args)
    assert [type(p) for p in points] == [t.JointKeyPoint, t.PoseKeyPoint, t.PoseKeyPoint]
    assert points[0].positions.tolist() == [-0.2, 0.4, -0.3, 0.0, -1.5, 0.0]  # a negative list is a value
    assert points[2].quat_xyzw.tolist() == [0.0, 1.0, 0.0, 0.0] and points[2].link == "tcp"
    assert args.scaling == 0.5


@pytest.mark.parametrize(
    "argv, says",
    [
        (["move"], "give the destination"),
        (["move", "--joint", "0,1", "--pose", "0.5,0,0.6"], "give the destination"),
        (["move", "--joint", "0,x,1"], "not a comma-separated list of numbers"),
        (["move", "--joint", "0,nan,1"], "value 2 is nan"),
        (["move", "--pose", "0.5,0"], "takes x,y,z or x,y,z,qx,qy,qz,qw"),
        (["move", "--joint", "0,1", "--scaling", "1.5"], "--scaling 1.5 is outside [0, 1]"),
        (["plan", "--joint", "0,1", "--planning-time", "-1"], "--planning-time -1.0 is not a number >= 0"),
        (["execute", "path.yaml", "--scaling", "-0.5"], "--scaling -0.5 is outside [0, 1]"),
        (["scene", "add", "box", "crate", "0.5,0,0.1", "0.1,0.1"], "takes 3"),
        (["scene", "add", "sphere", "ball", "0.5,0,0.1", "0.1,0.2"], "one size, its radius"),
        (["scene"], "scene needs an action"),
    ],
)
def test_bad_arguments_are_refused_before_connecting(argv, says, capsys):
    assert main(argv) == USAGE_ERROR
    err = capsys.readouterr().err
    assert says in err and "hint:" in err


def test_scene_add_makes_the_obstacle_it_names():
    box = motion.obstacle_of("box", "crate", " -0.5,0.2,0.1", "0.1,0.2,0.3")
    assert box.parts[0].xyz.tolist() == [-0.5, 0.2, 0.1] and box.parts[0].dimensions == (0.1, 0.2, 0.3)
    post = motion.obstacle_of("cylinder", "post", "0.4,0.4,0.4", "0.05,0.8")
    assert post.parts[0].kind == "cylinder" and post.parts[0].dimensions == (0.05, 0.8)


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_is_one_line_per_stage_in_a_log_and_a_redrawn_bar_on_a_terminal():
    stages = [
        t.Feedback("planning", 0.5),
        t.Feedback("planning", 1.0),
        t.Feedback("timing", 0.0),
        t.Feedback("executing", 0.25, tracking_error=0.0012),
        t.Feedback("executing", 0.75),
    ]
    log = io.StringIO()
    progress = motion.Progress(log)
    for feedback in stages:
        progress.update(feedback)
    progress.close(finished=True)
    assert log.getvalue() == "planning ...\ntiming ...\nexecuting ...\n"

    terminal = Terminal()
    progress = motion.Progress(terminal, width=10)
    for feedback in stages:
        progress.update(feedback)
    progress.close(finished=True)
    text = terminal.getvalue()
    assert "\rplanning   [#####.....]  50%" in text and "tracking error 1.2 mrad" in text
    lines = text.split("\n")
    assert len(lines) == 4 and lines[-1] == ""  # one finished line per stage
    assert all(line.rsplit("\r", 1)[-1].count("#") == 10 for line in lines[:3])  # each ends full


def test_a_path_file_is_read_back_by_execute(tmp_path):
    from sarathi_core.framework.path_file import read_path_file

    path = np.array([[0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0], [0.6, -1.3, 1.7, 0.4, 0.9, -0.5]])
    file = tmp_path / "path.yaml"
    motion.write_path(file, ("a1", "a2", "a3", "a4", "a5", "a6"), path, "planned by a test")
    assert file.read_text().startswith("# planned by a test\n")
    names, back = read_path_file(file)
    assert names == ["a1", "a2", "a3", "a4", "a5", "a6"]
    np.testing.assert_allclose(back, path)
