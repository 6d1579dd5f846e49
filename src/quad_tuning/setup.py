"""Build script of the quad_tuning package."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'quad_tuning'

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
    description='Grey Wolf Optimizer tuning: protocol, evaluators, the gwo_tuner node.',
    license='Apache-2.0',
    tests_require=['pytest'],
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'gwo_tuner = quad_tuning.tuner_node:main',
        ],
    },
)
