"""A second robot needs nothing of the KUKA package (issue 13): the Franka Panda of
examples/robots/sarathi_robot_panda, installed as a distribution of its own, plans and moves
through the whole graph, and no process that ran a component imported ``sarathi_robot_kuka``.

How the component processes are asked what they imported, without a test-only code path in the
product: the distribution and a ``sitecustomize`` module written by this test go on the
processes' PYTHONPATH. Python imports ``sitecustomize`` at the start of every interpreter (the
venv has none of its own), and this one registers an atexit hook that writes the process's
command line and ``sorted(sys.modules)`` into a report directory. The system is composed (one
component process, panda.yaml's ``compose: true``); the control loop's process, spawned by the
motion controller, reports the same way. The reports are read after the system has stopped.
"""

from __future__ import annotations

import ast
import importlib.util
import json
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

from sarathi_core.client import Sarathi, joint, pose

pytestmark = pytest.mark.system

ROOT = pathlib.Path(__file__).resolve().parents[1]
PANDA = ROOT / "examples" / "robots" / "sarathi_robot_panda"
SCENE = "examples/robots/sarathi_robot_panda/scene.yaml"  # as panda.yaml names it
KUKA = "sarathi_robot_kuka"
#: two sides of the box on the table (tcp at y = +-0.5 m, z = 0.28 m), rad: the straight line is blocked
LEFT = [0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785]
RIGHT = [-0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785]
COMPONENTS = ("robot", "path_planner", "trajectory_generator", "interpolator", "motion_controller", "command_processor")

SITECUSTOMIZE = '''\
"""Written by test/test_second_robot.py: at exit, report this process's modules (sys.modules)."""
import atexit
import json
import os
import sys

_PPID = os.getppid()


def _report():
    path = os.path.join(os.environ["SARATHI_TEST_MODULE_REPORTS"], f"{os.getpid()}.json")
    with open(path, "w") as out:
        json.dump({"pid": os.getpid(), "ppid": _PPID, "argv": sys.argv, "modules": sorted(sys.modules)}, out)


if os.environ.get("SARATHI_TEST_MODULE_REPORTS"):
    atexit.register(_report)
'''


def install(target: pathlib.Path, scratch: pathlib.Path) -> None:
    """pip-install the Panda distribution into `target`, as a user would into a plugin directory,
    from a copy in `scratch` (setuptools builds in the source tree). Without build isolation where
    the venv can build wheels itself (its setuptools 65 needs `wheel` for that); else pip brings
    the build backend into an isolated build environment, from the package index or its cache."""
    leave_out = shutil.ignore_patterns("build", "*.egg-info", "__pycache__")
    source = shutil.copytree(PANDA, scratch / PANDA.name, ignore=leave_out)
    isolation = ["--no-build-isolation"] if importlib.util.find_spec("wheel") else []
    command = [
        sys.executable,
        "-m",
        "pip",
        "install",
        "--quiet",
        "--no-deps",
        "--disable-pip-version-check",
        *isolation,
        "--target",
        str(target),
        str(source),
    ]
    done = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"pip could not install {PANDA}:\n{done.stdout}\n{done.stderr}"


def test_the_panda_distribution_imports_nothing_of_the_kuka_package():
    for path in sorted((PANDA / "sarathi_robot_panda").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            assert not any(n.split(".")[0] == KUKA for n in names), f"{path}:{node.lineno} imports {names}"


def test_the_panda_plans_and_moves_with_nothing_of_the_kuka_package_loaded(system, env, tmp_path):
    site, hook, reports = tmp_path / "site", tmp_path / "hook", tmp_path / "reports"
    install(site, tmp_path)
    hook.mkdir()
    reports.mkdir()
    (hook / "sitecustomize.py").write_text(SITECUSTOMIZE)
    env["PYTHONPATH"] = os.pathsep.join([str(hook), str(site), env.get("PYTHONPATH", "")])
    env["SARATHI_TEST_MODULE_REPORTS"] = str(reports)
    config = (PANDA / "panda.yaml").read_text()
    assert SCENE in config and "compose: true" in config
    # on a loaded 2-core machine a composed process can be starved for seconds: only a hang of a minute
    # latches the event processor's fault (which would stop the motions this test is about)
    config = config.replace(SCENE, str(ROOT / SCENE)).replace(
        "  event_processor:\n", "  event_processor:\n    parameters: {hung_after_s: 60.0}\n", 1
    )
    assert "hung_after_s" in config
    up = system(config)
    assert "11/11 components active" in up.output, up.output

    with Sarathi(timeout_s=20.0) as sarathi:
        robot = sarathi.status("robot")
        assert robot.plugin == "panda" and robot.values["tip_link"] == "panda_hand_tcp", robot
        start = sarathi.get_position()
        assert start.pose.frame == "panda_link0" and start.positions.shape == (8,)  # 7 arm joints, a finger

        # joint space: from the ready pose to the box's left
        done = sarathi.move_to(joint(LEFT), velocity_scaling=0.5)
        assert done.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8)) and done.path.shape[1] == 7
        assert done.final_error <= 0.005
        here = sarathi.get_position()
        assert np.max(np.abs(here.positions[:7] - LEFT)) <= 0.005
        assert here.positions[7] == pytest.approx(start.positions[7])  # the finger was held

        # Cartesian: to the tcp pose of RIGHT, around the box (the straight joint line hits it)
        target = sarathi.solve_fk(RIGHT)
        done = sarathi.move_to(pose(target.xyz, target.quat_xyzw), velocity_scaling=0.5)
        assert done.final_error <= 0.005 and len(done.path) >= 3, done.path
        here = sarathi.get_position()
        assert np.max(np.abs(here.pose.xyz - target.xyz)) <= 1e-3
        assert abs(float(np.dot(here.pose.quat_xyzw, target.quat_xyzw))) >= 1 - 1e-5
    up.stop()

    found = {r["pid"]: r for r in (json.loads(p.read_text()) for p in reports.glob("*.json"))}
    manager = next(r for r in found.values() if r["argv"][1:2] == ["up"])
    composed = [
        r
        for r in found.values()
        if r["ppid"] == manager["pid"] and r["argv"][0].endswith(os.path.join("bringup", "runner.py"))
    ]
    assert len(composed) == 1 and set(COMPONENTS) <= set(composed[0]["argv"]), (
        f"expected the one composed component process to report: {[r['argv'] for r in found.values()]}"
    )
    ran_components = {composed[0]["pid"]}  # and every process it started, theirs too
    while grown := {pid for pid, r in found.items() if r["ppid"] in ran_components} - ran_components:
        ran_components |= grown
    modules = {pid: found[pid]["modules"] for pid in ran_components}
    assert "sarathi_robot_panda.plugin" in modules[composed[0]["pid"]]
    assert any(
        "sarathi_control.motion_controller.loop_process" in m for pid, m in modules.items() if pid != composed[0]["pid"]
    ), "the control loop's process did not report"
    for pid, names in modules.items():
        loaded = [m for m in names if m.split(".")[0] == KUKA]
        assert not loaded, f"process {pid} ({' '.join(found[pid]['argv'])}) imported {loaded}"
