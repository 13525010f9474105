from glob import glob

from setuptools import find_packages, setup

package_name = 'twin_hull_plant'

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
    description='A twin-propeller hull simulator (example lockstep plant for the ship SIL).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'twin_hull_plant = twin_hull_plant.node:main',
        ],
    },
)
