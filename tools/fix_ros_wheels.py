"""Repair the two known defects of the ROS 2 Jazzy PyPI wheels inside a venv.

1. The message wheels' CMake export files name the wheel build machine's Python
   include directory and numpy include directory (under /opt/python/cp311-cp311).
   We rewrite them to this interpreter's include directory and numpy's.
2. The metadata of the build-tool wheels omits several packages colcon needs to
   build interfaces; requirements.lock lists them explicitly, and this script
   checks that they are present so that a broken lock fails early and clearly.

Only files inside the venv are touched. Usage: python fix_ros_wheels.py VENV
"""

from __future__ import annotations

import pathlib
import re
import sys
import sysconfig

REQUIRED_SHARE = (
    "ament_cmake_include_directories",
    "rosidl_core_generators",
    "ament_cmake_ros",
    "ament_cmake_gmock",
    "ament_cmake_gtest",
    "ament_cmake_pytest",
    "python_cmake_module",
    "rosidl_default_generators",
)

_FOREIGN_PYTHON_INCLUDE = re.compile(r"/opt/python/cp311-cp311/include/python3\.11")
_FOREIGN_NUMPY_INCLUDE = re.compile(r"/opt/python/cp311-cp311/lib/python3\.11/site-packages/numpy/(_core|core)/include")


def main(venv: pathlib.Path) -> int:
    import numpy  # the venv's numpy: this script runs with the venv's python

    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    share = venv / "share"
    missing = [name for name in REQUIRED_SHARE if not (share / name).is_dir()]
    if missing:
        print(f"fix_ros_wheels: missing ROS build packages: {', '.join(missing)}", file=sys.stderr)
        return 1
    patched = 0
    for path in share.glob("*/cmake/*.cmake"):
        text = path.read_text()
        new = _FOREIGN_PYTHON_INCLUDE.sub(python_include, text)
        new = _FOREIGN_NUMPY_INCLUDE.sub(numpy_include, new)
        if new != text:
            path.write_text(new)
            patched += 1
    print(f"fix_ros_wheels: patched {patched} CMake files", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1]).resolve()))
