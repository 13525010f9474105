from glob import glob

from setuptools import find_packages, setup

package_name = 'ship_trials'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Ship SIL maintainers',
    maintainer_email='ship-sil@example.com',
    description='Boat-side trial node: open-loop manoeuvres (odom in, cmd_wrench and phases '
                'out) with the safety rules of ship_core.trials.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'trial_node = ship_trials.trial_node:main',
        ],
    },
)
