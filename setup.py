"""ament_python package lugre_estimator (also installable with plain pip into a venv)."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'lugre_estimator'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='lugre_estimator developers',
    maintainer_email='dev@lugre-estimator.invalid',
    description='LuGre tyre-force and road-friction estimator (EKF) for ROS 2 Jazzy',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'lugre-curves = lugre_estimator.curves:main',
            'lugre-fit = lugre_estimator.fit:main',
            'lugre-replay = lugre_estimator.replay:main',
            'lugre_estimator_node = lugre_estimator.node:main',
            'lugre-play = lugre_estimator.player:main',
        ],
    },
)
