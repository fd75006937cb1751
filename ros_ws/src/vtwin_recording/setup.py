from setuptools import find_packages, setup

package_name = "vtwin_recording"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="vessel twin team",
    maintainer_email="twin@example.com",
    description="The recording/1 format of the vessel motion digital twin: topic schema, codec, rosbag2 MCAP files (crash-safe writer, check and repair), twin and campaign recordings. No rclpy.",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
