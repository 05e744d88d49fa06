"""ament_python package hgb_core (built by colcon, or pip-installed into .venv by make setup)."""
from setuptools import find_packages, setup

PACKAGE = 'hgb_core'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={PACKAGE: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    description="ROS-free base of the hybrid gas bearing rig toolkit: the graph's interface constants, the probe-block "
                "codec, modal conventions, the injection strategy grammar, the paper's constants, the CLI guard, "
                "the error types and the sensor-backend protocol.",
    license='Apache-2.0',
)
