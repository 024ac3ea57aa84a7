"""ament_python build of mobmanip_planner (colcon build, or pip install -e . in .venv)."""

from glob import glob
import os

from setuptools import find_packages, setup

package_name = "mobmanip_planner"
here = os.path.dirname(os.path.abspath(__file__))


def files(pattern):
    """Files (not folders) matching ``pattern``, relative to this folder, sorted."""
    return sorted(os.path.relpath(p, here) for p in glob(os.path.join(here, pattern)) if os.path.isfile(p))


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(where=here, exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml", "LICENSE"]),
        ("share/" + package_name + "/config", files("config/*.yaml")),
        ("share/" + package_name + "/config/robots", files("config/robots/*.yaml")),
        ("share/" + package_name + "/urdf", files("urdf/*.urdf")),
        ("share/" + package_name + "/launch", files("launch/*.py")),
        ("share/" + package_name + "/msg_docs", files("msg_docs/*.md")),
        ("share/" + package_name + "/bags", files("bags/*")),
    ],
    install_requires=["setuptools"],
    # `colcon test` (colcon-python-setup-py / ament_python) runs pytest when the package declares it
    # `pip install .[ray]`: mobmanip-sweep --ray (Ray is imported only when asked for)
    extras_require={"test": ["pytest"], "ray": ["ray==2.61.0"]},
    zip_safe=True,
    maintainer="Mobmanip Planner Maintainers",
    maintainer_email="mobmanip-planner@users.noreply.github.com",
    description="Mobile-manipulator motion planning after Pajak & Pajak (2016), ROS 2 Jazzy",
    license="Apache-2.0",
    license_files=["LICENSE"],
    entry_points={
        "console_scripts": [
            "mobmanip-run = mobmanip_planner.run:main",
            "mobmanip-planner = mobmanip_planner.ros.planner_node:main",
            "mobmanip-plant = mobmanip_planner.ros.plant_node:main",
            "mobmanip-scenario = mobmanip_planner.ros.scenario_node:main",
            "mobmanip-record = mobmanip_planner.ros.record_node:main",
            "mobmanip-replay = mobmanip_planner.ros.replay_node:main",
            "mobmanip-plot = mobmanip_planner.plot:main",
            "mobmanip-sweep = mobmanip_planner.sweep:main",
        ],
    },
)
