from setuptools import find_packages, setup

package_name = "sarathi_control"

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
    description="Sarathi's motion controller, sequencer, interpolator and free motion components.",
    license="Apache-2.0",
    entry_points={
        'console_scripts': [
            'motion_controller = sarathi_control.motion_controller.node:main',
            'sequencer = sarathi_control.sequencer.node:main',
            'interpolator = sarathi_control.interpolator.node:main',
            'free_motion = sarathi_control.free_motion.node:main',
        ],
        'sarathi.components': [
            'motion_controller = sarathi_control.motion_controller.node:MotionController',
            'sequencer = sarathi_control.sequencer.node:Sequencer',
            'interpolator = sarathi_control.interpolator.node:Interpolator',
            'free_motion = sarathi_control.free_motion.node:FreeMotion',
        ],
        'sarathi.controllers': [
            'time_invariant = sarathi_control.motion_controller.time_invariant:TimeInvariant',
            'trajectory_tracking = sarathi_control.motion_controller.trajectory_tracking:TrajectoryTracking',
            'time_optimal = sarathi_control.motion_controller.time_optimal:TimeOptimal',
        ],
        'sarathi.interpolators': [
            'cubic = sarathi_control.interpolator.cubic:Cubic',
            'trapezoidal = sarathi_control.interpolator.trapezoidal:Trapezoidal',
            'ruckig = sarathi_control.interpolator.jerk_limited:Ruckig',
        ],
    },
)
