import re
from pathlib import Path

from setuptools import find_packages, setup

package_name = "trigrid_agent"

setup(
    name=package_name,
    # the version lives in package.xml, where ROS tools read it; every package shares it
    version=re.search(r"<version>([^<]+)</version>",
                      (Path(__file__).parent / "package.xml").read_text()).group(1),
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # what makes `colcon test` run test/ with pytest
    zip_safe=True,
    maintainer="trigrid developers",
    maintainer_email="dev@trigrid.invalid",
    description="trigrid robot: the pure search core and its rclpy node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'agent_node = trigrid_agent.agent_node:main',
        ],
    },
)
