from setuptools import find_packages, setup

PACKAGE = "gpfrl_gym"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="GPFRL maintainers",
    maintainer_email="maintainers@users.noreply.gpfrlon.example",
    description="Gymnasium environments of the GPFRL plants (no ROS).",
    license="Apache-2.0",
)
