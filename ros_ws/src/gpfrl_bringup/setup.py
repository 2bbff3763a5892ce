from glob import glob

from setuptools import find_packages, setup

PACKAGE = "gpfrl_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="GPFRL maintainers",
    maintainer_email="maintainers@users.noreply.gpfrlon.example",
    description="Launch files and recording for the GPFRL experiments.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "mcap_record = gpfrl_bringup.recorder:main",
            "mcap_play = gpfrl_bringup.player:main",
            "mcap_recover = gpfrl_bringup.recover:main",
            "mcap_info = gpfrl_bringup.info:main",
            "khepera_demo = gpfrl_bringup.khepera_demo:main",
            "foxglove_live = gpfrl_bringup.foxglove_live:main",
            "robot_markers = gpfrl_bringup.robot_markers:main",
        ]
    },
)
