from setuptools import find_packages, setup

package_name = "sarathi_sim"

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
    description="Simulator of the KUKA arm server and Schunk SDH hand server (MuJoCo, UDP on loopback).",
    license="Apache-2.0",
    entry_points={
        'console_scripts': [
            'simulator = sarathi_sim.node:main',
        ],
    },
)
