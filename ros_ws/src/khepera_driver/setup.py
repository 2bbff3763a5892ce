from glob import glob

from setuptools import find_packages, setup

PACKAGE = "khepera_driver"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="GPFRL maintainers",
    maintainer_email="maintainers@users.noreply.gpfrlon.example",
    description="ROS 2 driver for the Khepera III robot.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["khepera_driver = khepera_driver.node:main"]},
)
