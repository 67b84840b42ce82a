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
    description="The KUKA KR5 sixx R850 + Schunk SDH for Sarathi: URDF, arm/hand server protocol, UDP links, robot plugins.",
    license="Apache-2.0",
    entry_points={
        'sarathi.robots': [
            'kuka_kr5_sdh = sarathi_robot_kuka.plugins:KukaKr5Sdh',
            'urdf_generic = sarathi_robot_kuka.plugins:UrdfGeneric',
        ],
    },
)
