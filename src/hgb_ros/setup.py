"""ament_python package hgb_ros (built by colcon, or pip-installed into .venv by make setup)."""
from setuptools import find_packages, setup

PACKAGE = 'hgb_ros'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    description="The rclpy side of hgb_core that every node shares: QoS profiles of the interface table, "
                "parameter declarations with descriptors, /diagnostics status, the spin-and-shutdown loop.",
    license='Apache-2.0',
)
