from glob import glob

from setuptools import setup

PACKAGE = 'hfuzzy_nav'


def tree(pattern):
    return [f for f in glob(pattern, recursive=True) if not f.endswith('/')]


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=[PACKAGE, 'sim_plant'],
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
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
        ],
    },
)
