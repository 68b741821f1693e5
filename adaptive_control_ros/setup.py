from glob import glob

from setuptools import find_packages, setup

package_name = "adaptive_control_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml", "README.md"]),
        ("share/" + package_name + "/config", glob("config/*.yaml") + glob("config/*.json")),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest (not unittest) on test/
    zip_safe=True,
    maintainer="adaptive_control_ros maintainers",
    maintainer_email="maintainers@adaptive-control-ros.invalid",
    description="Adaptive computed-torque, auto-tuning PID, robust and self-tuning controllers, observer, bag recorder and analysis.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "controller_node = adaptive_control_ros.nodes.controller_node:main",
            "observer_node = adaptive_control_ros.nodes.observer_node:main",
            "bag_recorder = adaptive_control_ros.recording.bag_recorder:main",
            "analyze = adaptive_control_ros.recording.analysis:main",
            "param_client = adaptive_control_ros.recording.param_client:main",
            "wait_sim_time = adaptive_control_ros.recording.wait_sim_time:main",
            "render = adaptive_control_ros.watching.render:main",
            "topic_tool = adaptive_control_ros.watching.topic_tool:main",
            "sim_status = adaptive_control_ros.watching.sim_status:main",
            "live_view = adaptive_control_ros.watching.live_view:main",
            "container = adaptive_control_ros.nodes.container:main",
        ],
    },
)
