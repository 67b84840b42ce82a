"""The layering the packages' imports obey, read from their source (pure Python, no ROS).

Each rule is one line: (what imports, what it must not import, why). A name is a dotted
module prefix; ``sarathi_robot_*`` stands for every robot package. Only package code is
read (``src/<package>/<package>/``), not tests or benches, and function-level imports
count as much as top-level ones.
"""

from __future__ import annotations

import ast
import dataclasses
import fnmatch
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]

RULES = (
    (
        "sarathi_core",
        "sarathi_planner",
        "the framework base knows no algorithm: it finds plugins and commands by entry point",
    ),
    (
        "sarathi_core",
        "sarathi_control",
        "the framework base knows no algorithm: it finds plugins and commands by entry point",
    ),
    ("sarathi_core", "sarathi_robot_*", "the framework base knows no robot: robots come as plugins of sarathi.robots"),
    ("sarathi_core", "sarathi_sim", "the framework base does not depend on the simulator"),
    ("sarathi_planner", "sarathi_robot_*", "planning works on any robot: the robot comes on /robot_description"),
    ("sarathi_planner", "sarathi_control", "planning does not depend on execution"),
    ("sarathi_planner", "sarathi_sim", "planning does not depend on the simulator"),
    ("sarathi_control", "sarathi_robot_*", "control works on any robot: the robot comes on /robot_description"),
    ("sarathi_control", "sarathi_planner", "control reaches planning and timing over ROS, never by import"),
    ("sarathi_control", "sarathi_sim", "control does not depend on the simulator"),
    ("sarathi_sim", "sarathi_robot_*", "the simulator keeps its own protocol implementation, so codec bugs show"),
    ("sarathi_robot_*", "sarathi_planner", "a robot package brings a robot, built on the framework base only"),
    ("sarathi_robot_*", "sarathi_control", "a robot package brings a robot, built on the framework base only"),
    ("sarathi_robot_*", "sarathi_sim", "a robot package must work with the real robot, not only the simulator"),
    (
        "sarathi_*.node",
        "sarathi_*.node",
        "components talk over ROS; a node shares code with another only through pure modules",
    ),
    ("*", "rclpy", "a pure core under each thin node: only nodes and the ROS glue may import rclpy"),
)

#: modules allowed to import rclpy (the ``*`` -> ``rclpy`` rule), as module-name patterns, with the reason
ROS_GLUE = (
    ("*.node", "a component's node"),
    ("sarathi_core.component*", "the lifecycle component base"),
    ("sarathi_core.ros*", "the framework's ROS glue: QoS, graph, actions, recording"),
    ("sarathi_core.bringup*", "starts and manages the nodes"),
    ("sarathi_core.cli*", "the CLI talks to the running graph"),
    ("sarathi_core.client*", "the client library talks to the running graph"),
    ("sarathi_control.motion_controller.loop_process", "the control loop's own process and node"),
)


@dataclasses.dataclass(frozen=True)
class Violation:
    module: str  # the importing module, dotted
    line: int
    imported: str  # the imported module, dotted
    reason: str

    def __str__(self) -> str:
        return f"{self.module}:{self.line} imports {self.imported}: {self.reason}"


def _matches(module: str, pattern: str) -> bool:
    """`module` is `pattern` or inside it; `pattern` may hold ``*`` (e.g. ``sarathi_robot_*``, ``*.node``)."""
    if "*" not in pattern:
        return module == pattern or module.startswith(pattern + ".")
    parts = module.split(".")
    return any(fnmatch.fnmatchcase(".".join(parts[:i]), pattern) for i in range(1, len(parts) + 1))


def package_modules(src: pathlib.Path) -> dict[str, pathlib.Path]:
    """Dotted name -> file of every module of package code under `src` (``src/<pkg>/<pkg>/**.py``)."""
    modules = {}
    for package_dir in sorted(p for p in src.iterdir() if p.is_dir()):
        code = package_dir / package_dir.name
        for path in sorted(code.rglob("*.py")) if code.is_dir() else ():
            relative = path.relative_to(package_dir).with_suffix("")
            parts = relative.parts[:-1] if relative.name == "__init__" else relative.parts
            modules[".".join(parts)] = path
    return modules


def imports_of(module: str, path: pathlib.Path) -> list[tuple[int, str]]:
    """(line, imported module) of every import in the file, relative imports resolved."""
    tree = ast.parse(path.read_text(), str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            found.append((node.lineno, base))
            # `from pkg import node` imports the module pkg.node
            found += [(node.lineno, f"{base}.{alias.name}") for alias in node.names if alias.name == "node"]
    return found


def _component_of(module: str) -> str:
    """The component a node module belongs to (``sarathi_planner.path_planner.node`` -> its parent)."""
    return module.rpartition(".")[0]


def violations(src: pathlib.Path) -> list[Violation]:
    """Every import under `src` that breaks a rule of RULES."""
    found = []
    for module, path in package_modules(src).items():
        for line, imported in imports_of(module, path):
            for importer, forbidden, reason in RULES:
                if not (_matches(module, importer) and _matches(imported, forbidden)):
                    continue
                if forbidden == "rclpy" and any(_matches(module, glue) for glue, _ in ROS_GLUE):
                    continue
                if forbidden.endswith(".node") and _component_of(module) == _component_of(imported):
                    continue
                if importer.startswith("sarathi_robot_") and imported.split(".")[0] == module.split(".")[0]:
                    continue
                found.append(Violation(module, line, imported, reason))
    return found


def test_the_packages_obey_the_layering():
    found = violations(ROOT / "src")
    assert not found, "imports that break the layering (rules at the top of test/test_layering.py):\n" + "\n".join(
        map(str, found)
    )


def test_the_modules_read_are_the_packages_code():
    modules = package_modules(ROOT / "src")
    for expected in (
        "sarathi_core.robot.node",
        "sarathi_planner.path_planner.node",
        "sarathi_sim.wire",
        "sarathi_robot_kuka.plugins",
        "sarathi_control.motion_controller.loop_process",
    ):
        assert expected in modules
    assert not any(".test" in name or name.startswith("test") for name in modules)


# ------------------------------------------------------------- the rules bite
#: imports the layering was made to end (issue 13), each as (file in a fixture tree, source line)
BAD_IMPORTS = (
    (
        "sarathi_planner/sarathi_planner/path_planner/node.py",
        "from sarathi_robot_kuka.description import PASSIVE_JOINTS",
    ),
    (
        "sarathi_planner/sarathi_planner/path_planner/world.py",
        "def f():\n    from sarathi_robot_kuka.kinematics import K",
    ),
    (
        "sarathi_control/sarathi_control/interpolator/node.py",
        "from sarathi_robot_kuka.description import PASSIVE_JOINTS",
    ),
    (
        "sarathi_control/sarathi_control/motion_controller/node.py",
        "from sarathi_robot_kuka.kinematics import Kinematics",
    ),
    ("sarathi_core/sarathi_core/cli/demo.py", "from sarathi_planner.trajectory_generator import interface, plots"),
    ("sarathi_core/sarathi_core/cli/plot.py", "from sarathi_robot_kuka.description import ACTIVE_JOINTS"),
    ("sarathi_core/sarathi_core/cli/motion.py", "from sarathi_planner.trajectory_generator.reference import x"),
    ("sarathi_core/sarathi_core/reporter/node.py", "from sarathi_robot_kuka.kinematics import Kinematics"),
    (
        "sarathi_control/sarathi_control/interpolator/node.py",
        "from sarathi_planner.trajectory_generator.node import LATCHED",
    ),
    ("sarathi_sim/sarathi_sim/servers.py", "from sarathi_robot_kuka.protocol import ArmCommand"),
    ("sarathi_planner/sarathi_planner/collision/checker.py", "import rclpy"),
    ("sarathi_robot_acme/sarathi_robot_acme/plugins.py", "from sarathi_control.motion_controller import interface"),
    ("sarathi_core/sarathi_core/estimator/node.py", "from ..reporter import node"),
)


def _fixture_tree(root: pathlib.Path, files: dict[str, str]) -> pathlib.Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        for parent in path.relative_to(root).parents:
            if len(parent.parts) >= 2:  # every package directory below src/<pkg>/
                (root / parent / "__init__.py").touch()
        path.write_text(text + "\n")
    return root


def test_each_import_the_layering_ended_is_caught(tmp_path):
    for index, (name, line) in enumerate(BAD_IMPORTS):
        src = _fixture_tree(tmp_path / f"tree{index}", {name: line})
        found = violations(src)
        module = name.split("/", 1)[1].removesuffix(".py").replace("/", ".")
        assert found and all(v.module == module for v in found), f"{name}: {line!r} -> {found}"


def test_allowed_imports_pass_on_a_fixture_tree(tmp_path):
    src = _fixture_tree(
        tmp_path,
        {
            "sarathi_core/sarathi_core/robot/node.py": "import rclpy\nfrom sarathi_core.robot import kinematics",
            "sarathi_core/sarathi_core/ros/qos.py": "from rclpy.qos import QoSProfile",
            "sarathi_planner/sarathi_planner/path_planner/node.py": "from sarathi_core.robot.kinematics import K\n"
            "from sarathi_planner.path_planner import world",
            "sarathi_robot_acme/sarathi_robot_acme/plugins.py": "from sarathi_robot_acme import links\n"
            "from sarathi_core.robot.mock import MockRobot",
            "sarathi_control/sarathi_control/sequencer/node.py": "from sarathi_core.component import Component",
        },
    )
    assert violations(src) == []
