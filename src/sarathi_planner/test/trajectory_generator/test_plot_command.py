"""``sarathi plot trajectory``: clear refusals with a hint, and the PNGs written where asked."""

from __future__ import annotations

import pathlib

import pytest
from PIL import Image

from sarathi_core.cli.main import USAGE_ERROR, main

#: KUKA's home and the demo's two joint targets of the KR5's arm, rad
PATH_FILE = """\
joint_names: [a1, a2, a3, a4, a5, a6]
points:
  - [0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0]
  - [0.6, -1.3, 1.7, 0.4, 0.9, -0.5]
  - [-0.6, -1.7, 2.0, -0.4, 1.1, 0.7]
"""


def test_plot_trajectory_with_an_unknown_generator_fails_with_a_hint(tmp_path, capsys):
    code = main(["plot", "trajectory", "--generators", "toppra,warp_drive", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == USAGE_ERROR
    assert "'warp_drive'" in err and "hint:" in err and "toppra" in err and "ruckig" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("scaling", ["0", "1.5", "-0.5", "nan"])
def test_plot_trajectory_refuses_a_velocity_scaling_outside_0_1(scaling, tmp_path, capsys):
    code = main(["plot", "trajectory", "--velocity-scaling", scaling, "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == USAGE_ERROR and "outside (0, 1]" in err and "hint:" in err


@pytest.mark.parametrize(
    "text, says",
    [
        (None, "cannot read"),
        ("joint_names: [a1, a2\npoints: []\n", "not valid YAML at line 2"),
        ("points: [[0, 0], [1, 1]]\n", "no joint_names and points"),
        ("joint_names: [a1, a2]\npoints: [[0, 0], [1, x]]\n", "point 2"),
        ("joint_names: [a1, warp]\npoints: [[0, 0], [1, 1]]\n", "no joint 'warp'"),
    ],
)
def test_plot_trajectory_refuses_a_bad_path_file_with_a_hint(text, says, tmp_path, capsys):
    path = tmp_path / "path.yaml"
    if text is not None:
        path.write_text(text)
    code = main(["plot", "trajectory", "--path", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 1 and says in err and "hint:" in err


def test_plot_trajectory_writes_the_pngs_into_the_directory_given(tmp_path, capsys):
    path = tmp_path / "path.yaml"
    path.write_text(PATH_FILE)
    out = tmp_path / "plots"
    code = main(
        [
            "plot",
            "trajectory",
            "--generators",
            "toppra,ruckig",
            "--velocity-scaling",
            "0.5",
            "--path",
            str(path),
            "--out",
            str(out),
        ]
    )
    printed = capsys.readouterr().out.split()
    assert code == 0
    assert printed == [str(out / f"trajectory_{n}.png") for n in ("toppra", "ruckig", "comparison")]
    for name in printed:
        with Image.open(pathlib.Path(name)) as image:
            assert image.format == "PNG" and image.size == (1200, 1000)
