from glob import glob

from setuptools import find_packages, setup

PACKAGE = "gpfrl_core"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),  # the node's parameters
        (f"share/{PACKAGE}/learners", glob("learners/*.yaml")),  # learner configurations
        (f"share/{PACKAGE}/tasks", glob("tasks/*.yaml")),  # task files
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="GPFRL maintainers",
    maintainer_email="maintainers@users.noreply.gpfrlon.example",
    description="GPFRL learning library.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["gpfrl_node = gpfrl_core.node:main"]},
)
