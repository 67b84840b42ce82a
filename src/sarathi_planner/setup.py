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
            'rrt_connect = sarathi_planner.path_planner.ompl_planners:RRTConnect',
            'rrt = sarathi_planner.path_planner.ompl_planners:RRT',
            'rrt_star = sarathi_planner.path_planner.ompl_planners:RRTstar',
            'informed_rrt_star = sarathi_planner.path_planner.ompl_planners:InformedRRTstar',
            'sorrt_star = sarathi_planner.path_planner.ompl_planners:SORRTstar',
            'bit_star = sarathi_planner.path_planner.ompl_planners:BITstar',
            'aorrtc = sarathi_planner.path_planner.ompl_planners:AORRTC',
            'prm = sarathi_planner.path_planner.ompl_planners:PRM',
            'prm_star = sarathi_planner.path_planner.ompl_planners:PRMstar',
            'fmt = sarathi_planner.path_planner.ompl_planners:FMT',
            'bfmt = sarathi_planner.path_planner.ompl_planners:BFMT',
            'kpiece = sarathi_planner.path_planner.ompl_planners:KPIECE1',
            'bkpiece = sarathi_planner.path_planner.ompl_planners:BKPIECE1',
            'lbkpiece = sarathi_planner.path_planner.ompl_planners:LBKPIECE1',
        ],
        'sarathi.scene_loaders': [
            'inventor = sarathi_planner.scene.inventor:InventorLoader',
            'yaml = sarathi_planner.scene.yaml_format:YamlSceneLoader',
        ],
        'sarathi.cli': [
            'plot = sarathi_planner.trajectory_generator.plot_command:PlotCommand',
        ],
        'sarathi.trajectory_generators': [
            'toppra = sarathi_planner.trajectory_generator.time_optimal:Toppra',
            'spline_scaling = sarathi_planner.trajectory_generator.spline_scaling:SplineScaling',
            'ruckig = sarathi_planner.trajectory_generator.jerk_limited:Ruckig',
        ],
    },
)
