from glob import glob

from setuptools import find_packages, setup

PACKAGE = "gpfrl_sim"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/worlds", glob("worlds/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="GPFRL maintainers",
    maintainer_email="maintainers@users.noreply.gpfrlon.example",
    description="Simulation for the GPFRL experiments.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "khepera_sim = gpfrl_sim.khepera_sim_node:main",
            "cartpole_sim = gpfrl_sim.cartpole_node:main",
            "dc_motor_sim = gpfrl_sim.dc_motor_node:main",
        ]
    },
)
