from glob import glob

from setuptools import find_packages, setup

package_name = "trajectory_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml", "README.md"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest (not unittest) on test/
    zip_safe=True,
    maintainer="adaptive_control_ros maintainers",
    maintainer_email="maintainers@adaptive-control-ros.invalid",
    description="Reference trajectories of the seeds with analytic derivatives, published in sim time.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "trajectory_node = trajectory_ros.trajectory_node:main"
        ],
    },
)
