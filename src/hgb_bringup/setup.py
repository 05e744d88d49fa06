"""ament_python package hgb_bringup (built by colcon, or pip-installed into .venv by make setup)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'hgb_bringup'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/launch', glob('launch/*.launch.py')),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml') + glob('config/*.nce')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    description='The rig application: the launch file and the graph parameter files (rig, sim, twin), the graph runner hgb-graph and its report, campaigns (hgb-campaign: run, analyse, export).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'hgb-graph = hgb_bringup.graph:main',
            'hgb-campaign = hgb_bringup.campaign:main',
            'hgb-runup = hgb_bringup.runup:main',
            'hgb-balance = hgb_bringup.balance:main',
            'rig_check = hgb_bringup.rig_check:main',
        ],
    },
)
