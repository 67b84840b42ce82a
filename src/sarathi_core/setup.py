from setuptools import find_packages, setup

package_name = "sarathi_core"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={package_name: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    description="Sarathi's component framework, lifecycle manager, bringup, CLI, core components and the robot-agnostic robot model.",
    license="Apache-2.0",
    entry_points={
        'console_scripts': [
            'sarathi = sarathi_core.cli.main:main',
            'command_processor = sarathi_core.command_processor.node:main',
            'estimator = sarathi_core.estimator.node:main',
            'parameter_estimator = sarathi_core.parameter_estimator.node:main',
            'event_processor = sarathi_core.event_processor.node:main',
            'reporter = sarathi_core.reporter.node:main',
            'robot = sarathi_core.robot.node:main',
            'gateway = sarathi_core.gateway.node:main',
            'viewer = sarathi_core.viewer.node:main',
            'component_runner = sarathi_core.bringup.runner:main',
        ],
        'sarathi.components': [
            'command_processor = sarathi_core.command_processor.node:CommandProcessor',
            'estimator = sarathi_core.estimator.node:Estimator',
            'parameter_estimator = sarathi_core.parameter_estimator.node:ParameterEstimator',
            'event_processor = sarathi_core.event_processor.node:EventProcessor',
            'reporter = sarathi_core.reporter.node:Reporter',
            'robot = sarathi_core.robot.node:Robot',
            'gateway = sarathi_core.gateway.node:Gateway',
            'viewer = sarathi_core.viewer.node:Viewer',
        ],
        'sarathi.cli': [
            'view = sarathi_core.cli.view:ViewCommand',
        ],
        'sarathi.robots': [
            'mock = sarathi_core.robot.mock:MockRobot',
        ],
        'sarathi.estimators': [
            'kalman = sarathi_core.estimator.kalman:KalmanEstimator',
        ],
    },
)
