from glob import glob
import os

from setuptools import find_packages, setup

package_name = "bob_retarget"


def share(*dirs):
    """Install each data folder under share/bob_retarget/, keeping its sub-folders."""
    out = []
    for d in dirs:
        for path in glob(os.path.join(d, "**", "*"), recursive=True):
            if os.path.isfile(path):
                out.append((os.path.join("share", package_name, os.path.dirname(path)), [path]))
    return out


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        *share("config", "clips", "data"),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Bob maintainers",
    maintainer_email="bob-maintainers@example.com",
    description=open("package.xml").read().split("<description>")[1].split("</description>")[0],
    license="Apache-2.0",
    entry_points={"console_scripts": ["retarget_node = bob_retarget.nodes.retarget_node:main"]},
)
