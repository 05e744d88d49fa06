"""ament_python package hgb_sensors (built by colcon, or pip-installed into .venv by make setup)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'hgb_sensors'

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
    extras_require={'daqmx': ['nidaqmx>=1.7']},   # the rig PC: NI-DAQmx backends
    zip_safe=False,
    description="Probe, encoder and pressure acquisition for the hybrid gas bearing rig: sensor_node and its backends (simulated table, replay; the twin comes from hgb_model; NI-DAQmx), the recorder.",
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sensor_node = hgb_sensors.sensor_node:main',
            'recorder_node = hgb_sensors.recorder_node:main',
            'hgb-record = hgb_sensors.recorder_node:cli',
        ],
        'hgb_sensors.backends': [          # sensor_node's backends (hgb_core.backend); hgb_model adds twin
            'table = hgb_sensors.simulator:TableSource',
            'replay = hgb_sensors.replay:ReplaySource',
            'daqmx = hgb_sensors.daqmx:DaqmxSource',
        ],
    },
)
