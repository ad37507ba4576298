"""bridge_sim: train-bridge interaction after AAR report R-447 (ament_python package)."""
import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'bridge_sim'
share = os.path.join('share', package_name)

data_files = [
    ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
    (share, ['package.xml']),
]
# Config and launch files, installed only where present.
for pattern, dest in [
    ('config/*.yaml', os.path.join(share, 'config')),
    ('config/bridges/*.yaml', os.path.join(share, 'config', 'bridges')),
    ('config/trains/*.yaml', os.path.join(share, 'config', 'trains')),
    ('config/scenarios/*.yaml', os.path.join(share, 'config', 'scenarios')),
    ('config/ros/*.yaml', os.path.join(share, 'config', 'ros')),
    ('config/foxglove/*.json', os.path.join(share, 'config', 'foxglove')),
    ('launch/*.py', os.path.join(share, 'launch')),
]:
    files = sorted(glob(pattern))
    if files:
        data_files.append((dest, files))

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'bench.*']),
    # The validation report's prose (jinja2 templates), read with jinja2.PackageLoader.
    package_data={'bridge_sim.reports.validation': ['templates/*.md.j2']},
    data_files=data_files,
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='bridge_sim maintainers',
    maintainer_email='maintainers@bridge-sim.org',
    description='Impact factors of railway bridges from simulating the train and the bridge '
                'together, after AAR report R-447 (1981).',
    license='Apache-2.0',
    python_requires='>=3.11',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'bridge-sim = bridge_sim.cli:main',
            'bridge_node = bridge_sim.ros.bridge_node:main',
            'vehicle_node = bridge_sim.ros.vehicle_node:main',
            'monitor_node = bridge_sim.ros.monitor_node:main',
            'recorder_node = bridge_sim.ros.recorder_node:main',
            'scene_node = bridge_sim.ros.scene_node:main',
        ],
    },
)
