"""ament_python package hgb_dashboard (built by colcon, or pip-installed into .venv by make setup)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'hgb_dashboard'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    description='The rig\'s live view in the browser: orbit, spectrum, Campbell diagram with identified vs predicted modes, injection and node health (Bokeh server).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'dashboard_node = hgb_dashboard.dashboard_node:main',
            'hgb-dashboard = hgb_dashboard.dashboard_node:main',
        ],
    },
)
