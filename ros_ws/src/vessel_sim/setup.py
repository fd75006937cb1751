from glob import glob

from setuptools import find_packages, setup

package_name = "vessel_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="vessel twin team",
    maintainer_email="twin@example.com",
    description="Nodes of the vessel motion digital twin: the simulator (hull motions and point IMUs), the recorder and replay",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "vessel_sim = vessel_sim.sim_node:main",
        "recorder = vessel_sim.recorder_node:main",
        "replay = vessel_sim.replay:main",
    ]},
)
