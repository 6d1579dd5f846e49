"""Build script of the quad_logging package."""
from setuptools import find_packages, setup

package_name = 'quad_logging'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='quad attitude control maintainers',
    maintainer_email='maintainers@quad-attitude-control.invalid',
    description='Keeping and watching a flight: the rosbag2 buffer and the Foxglove live view.',
    license='Apache-2.0',
    tests_require=['pytest'],
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'live_view = quad_logging.live_view:main',
            'attitude_euler = quad_logging.attitude_euler:main',
        ],
    },
)
