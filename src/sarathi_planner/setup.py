from setuptools import find_packages, setup

package_name = "sarathi_planner"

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
    description="Sarathi's scene model, collision checking, path planner and trajectory generator components.",
    license="Apache-2.0",
    entry_points={
        'console_scripts': [
            'path_planner = sarathi_planner.path_planner.node:main',
            'trajectory_generator = sarathi_planner.trajectory_generator.node:main',
        ],
        'sarathi.components': [
            'path_planner = sarathi_planner.path_planner.node:PathPlanner',
            'trajectory_generator = sarathi_planner.trajectory_generator.node:TrajectoryGenerator',
        ],
        'sarathi.planners': [
            'pending = sarathi_planner.path_planner.interface:PendingPlanner',
        ],
        'sarathi.trajectory_generators': [
            'pending = sarathi_planner.trajectory_generator.interface:PendingTrajectoryGenerator',
        ],
    },
)
