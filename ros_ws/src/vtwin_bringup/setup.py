from glob import glob

from setuptools import find_packages, setup

package_name = "vtwin_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="vessel twin team",
    maintainer_email="twin@example.com",
    description="The vessel twin's command line (vtwin) and launch: simulator, motion monitor, recorder and viewer",
    license="Apache-2.0",
    entry_points={"console_scripts": ["vtwin = vtwin_bringup.cli:main"]},
)
