"""Build script: a pip-installable package that is also an ament_python package.

colcon (ament_python) reads setup.cfg's script_dir, so the console scripts
land in <prefix>/lib/wave_mpc_ros where `ros2 run` looks; a plain pip install
puts the same scripts on PATH.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "wave_mpc_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    package_data={PACKAGE: ["data/*.yaml", "data/*.csv"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/config/waves", glob("config/waves/*.yaml")),
    ],
    python_requires=">=3.11",
    install_requires=["numpy", "scipy", "pyyaml", "matplotlib"],
    extras_require={"test": ["pytest", "ruff", "hypothesis"]},
    zip_safe=True,
    maintainer="wave_mpc_ros developers",
    maintainer_email="maintainers@users.noreply.wavempcros.example",
    description="Wave-aware station keeping MPC for a vLBV300 ROV, as ROS 2 nodes.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "wave-mpc = wave_mpc_ros.cli:main",
        ],
    },
)
