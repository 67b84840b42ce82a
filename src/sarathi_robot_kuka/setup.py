from setuptools import find_packages, setup

package_name = "sarathi_robot_kuka"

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
    description="Sarathi's robot component: KUKA KR5 sixx R850 + Schunk SDH plugin, generic URDF plugin, kinematics.",
    license="Apache-2.0",
    entry_points={
        'console_scripts': [
            'robot = sarathi_robot_kuka.robot.node:main',
        ],
        'sarathi.components': [
            'robot = sarathi_robot_kuka.robot.node:Robot',
        ],
        'sarathi.robots': [
            'kuka_kr5_sdh = sarathi_robot_kuka.robot.plugins:KukaKr5Sdh',
            'urdf_generic = sarathi_robot_kuka.robot.plugins:UrdfGeneric',
        ],
    },
)
