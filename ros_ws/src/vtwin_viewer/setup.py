from setuptools import find_packages, setup

package_name = "vtwin_viewer"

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
    description="Rerun viewer of the vessel motion digital twin: recordings to .rrd, the live viewer node, diagnosis plots as .rrd.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["viewer = vtwin_viewer.viewer_node:main"]},
)
