from glob import glob

from setuptools import setup

PACKAGE = 'hfuzzy_nav'
# Layers, lowest first (test_layers.py): core; bags (the file format); ros (the nodes);
# what a user runs: sim, studies, sysid, launching, reports; then cli (one module per
# command, cli/bench one per benchmark).
SUBPACKAGES = ('core', 'bags', 'ros', 'sim', 'studies', 'sysid', 'launching', 'reports', 'cli',
               'cli.bench')


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=[PACKAGE] + [f'{PACKAGE}.{sub}' for sub in SUBPACKAGES] + ['sim_plant'],
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml', 'LICENSE']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
        (f'share/{PACKAGE}/launch', glob('launch/*.launch.py')),
        (f'share/{PACKAGE}/config/rules', glob('config/rules/*.yaml')),
        (f'share/{PACKAGE}/config/controllers', glob('config/controllers/*.yaml')),
        (f'share/{PACKAGE}/config/scenarios', glob('config/scenarios/*.yaml')),
    ],
    install_requires=['setuptools', 'numpy', 'scipy', 'PyYAML'],
    zip_safe=True,
    maintainer='hfuzzy_nav developers',
    maintainer_email='hfuzzy-nav@example.org',
    description='Hierarchical fuzzy navigation of differential-drive robots (ROS 2)',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'hfuzzy-nav = hfuzzy_nav.cli:main',
            'odometry = hfuzzy_nav.ros.odometry:main',
            'fuzzy_steering = hfuzzy_nav.ros.fuzzy_steering:main',
            'velocity_controller = hfuzzy_nav.ros.velocity_controller:main',
            'path_publisher = hfuzzy_nav.ros.path_publisher:main',
            'diff_drive_sim = hfuzzy_nav.ros.diff_drive_sim:main',
            'recorder = hfuzzy_nav.ros.recorder:main',
            'excitation = hfuzzy_nav.ros.excitation:main',
        ],
    },
)
