import pytest

from sarathi_core.bringup.config import parse_config
from sarathi_core.framework.errors import ConfigError

KNOWN = [
    "event_processor",
    "reporter",
    "robot",
    "estimator",
    "path_planner",
    "command_processor",
    "trajectory_generator",
    "motion_controller",
    "sequencer",
    "interpolator",
]


def test_components_come_up_after_what_they_depend_on():
    config = parse_config(
        """
components:
  command_processor:
  path_planner:
  robot: {plugin: kuka, parameters: {host_port: 5000}}
  event_processor:
""",
        KNOWN,
    )
    order = [c.name for c in config.components]
    assert order.index("robot") < order.index("path_planner") < order.index("command_processor")
    assert order.index("event_processor") < order.index("robot")
    robot = config.component("robot")
    assert robot.plugin == "kuka" and robot.parameters == {"host_port": 5000}
    assert config.component("estimator") is None  # not listed: does not run


def test_a_subset_is_just_a_shorter_list():
    config = parse_config("components: {robot: }", KNOWN)
    assert [c.name for c in config.components] == ["robot"]


@pytest.mark.parametrize(
    "text, message, hint",
    [
        ("components: {robott: }", "unknown component 'robott'", "robot"),
        ("components:\n  robot: {plugin: x}\n bad: indent", "not valid YAML at line", "indentation"),
        ("- a list", "top level must be a mapping", "components:"),
        ("components: {}", "'components' must map", "robot"),
        ("componets: {robot: }", "unknown key(s) componets", "components"),
        ("components: {robot: {plugn: x}}", "unknown key(s) plugn in components.robot", "plugin"),
        ("components: {robot: {parameters: [1, 2]}}", "parameters must map", "position_tolerance"),
        ("components: {robot: {parameters: {a: {b: 1}}}}", "unsupported value", "numbers"),
        ("components: {robot: {after: [path_planner]}, path_planner: {after: [robot]}}", "cycle", "after"),
        ("startup_timeout_s: -1\ncomponents: {robot: }", "positive number", "startup_timeout_s"),
    ],
)
def test_malformed_configs_say_what_and_where(text, message, hint):
    with pytest.raises(ConfigError) as caught:
        parse_config(text, KNOWN, source="my.yaml")
    assert message in caught.value.message
    assert hint in caught.value.hint
    assert caught.value.message.startswith("my.yaml") or "cycle" in caught.value.message


def test_parameters_are_checked_against_the_specs_and_ints_become_floats():
    from sarathi_core.bringup.config import check_parameters
    from sarathi_core.framework.parameters import ParameterSpec

    specs = {
        "robot": {
            "position_tolerance": ParameterSpec(
                "position_tolerance", 0.01, "Tolerance, rad.", min_value=0.0, max_value=0.5
            ),
            "host_port": ParameterSpec("host_port", 1, "Port.", min_value=1, max_value=65535),
        }
    }
    config = parse_config("components: {robot: {parameters: {position_tolerance: 0, host_port: 80}}}", KNOWN)
    checked = check_parameters(config, specs)
    value = checked.component("robot").parameters["position_tolerance"]
    assert value == 0.0 and isinstance(value, float)
    for text, message, hint in [
        ("{speed: 1}", "robot has no parameter 'speed'", "host_port, position_tolerance"),
        ("{host_port: abc}", "'host_port' takes an integer, got 'abc'", "Port."),
        ("{position_tolerance: 9}", "above its maximum 0.5", "from 0 to 0.5"),
    ]:
        bad = parse_config(f"components: {{robot: {{parameters: {text}}}}}", KNOWN, source="c.yaml")
        with pytest.raises(ConfigError) as caught:
            check_parameters(bad, specs)
        assert message in caught.value.message and caught.value.message.startswith("c.yaml")
        assert hint in caught.value.hint


def test_after_must_name_known_components():
    with pytest.raises(ConfigError, match="unknown component 'ghost'"):
        parse_config("components: {robot: {after: [ghost]}}", KNOWN)
