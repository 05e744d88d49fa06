"""ament_python package hgb_injection (built by colcon, or pip-installed into .venv by make setup)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'hgb_injection'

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
    description='Piezo-controlled air injection of the hybrid gas bearing: the injection node, setpoint limits, slew rate, safe state, the NI-DAQmx output driver, the closed-loop supervisor.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'injection_node = hgb_injection.injection_node:main',
            'supervisor_node = hgb_injection.supervisor_node:main',
            'hgb-piezo-map = hgb_injection.piezo_map:main',
        ],
    },
)
