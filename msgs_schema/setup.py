from glob import glob

from setuptools import find_packages, setup

package_name = "msgs_schema"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["robots/*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml", "README.md"]),
        ("share/" + package_name + "/config", glob("config/*.yaml") + glob("config/*.xml")),
        ("share/" + package_name + "/robots", glob("msgs_schema/robots/*.xml")),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest (not unittest) on test/
    zip_safe=True,
    maintainer="adaptive_control_ros maintainers",
    maintainer_email="maintainers@adaptive-control-ros.invalid",
    description="Topic names, QoS profiles, labelled Float64MultiArray layouts and the validated-parameter helper shared by the project's nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [

        ],
    },
)
