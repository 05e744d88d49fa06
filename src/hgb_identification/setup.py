"""ament_python package hgb_identification (built by colcon, or pip-installed into .venv by make setup)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'hgb_identification'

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
    description='Modal identification (natural frequencies, damping factors, whirl) of the rotor from the probe signals, online and offline.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'identification_node = hgb_identification.identification_node:main',
            'hgb-identify = hgb_identification.cli:main',
        ],
    },
)
