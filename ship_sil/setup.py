from glob import glob

from setuptools import find_packages, setup

package_name = 'ship_sil'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={'ship_sil.run': ['fastdds_profile.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Ship SIL maintainers',
    maintainer_email='ship-sil@example.com',
    description='SIL orchestration: scenarios, offline closed loop, isolation.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder = ship_sil.bags.recorder:main',
            'vessel_emulator = ship_sil.vessel.emulator:main',
            'pingpong = ship_sil.tools.pingpong:main',
            'smoke_talker = ship_sil.tools.smoke:talker_main',
            'smoke_listener = ship_sil.tools.smoke:listener_main',
        ],
    },
)
