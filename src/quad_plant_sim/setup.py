"""Build script of the quad_plant_sim package."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'quad_plant_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='quad attitude control maintainers',
    maintainer_email='maintainers@quad-attitude-control.invalid',
    description='3-DoF quadrotor stand model and the plant_sim node.',
    license='Apache-2.0',
    tests_require=['pytest'],
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'plant_sim = quad_plant_sim.plant_sim_node:main',
            'sim_graph = quad_plant_sim.sim_graph:main',
        ],
    },
)
