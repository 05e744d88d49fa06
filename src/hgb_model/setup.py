"""ament_python package hgb_model (built by colcon, or pip-installed into .venv by make setup)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'hgb_model'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={PACKAGE: ['data/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    description="Modified Reynolds equation model of the hybrid gas bearing and finite-element rotor model; online predictions of the rotor's modes.",
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'model_node = hgb_model.model_node:main',
            'hgb-model = hgb_model.cli:main',
            'hgb-twin = hgb_model.twin.cli:run',
            'hgb-cfd = hgb_model.cfd.cli:main',
        ],
        'hgb_sensors.backends': [          # the twin backend of sensor_node (hgb_core.backend)
            'twin = hgb_model.twin.backend:TwinSource',
        ],
    },
)
