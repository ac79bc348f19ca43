"""Package list for setuptools: cegis, with cegis.lang in lang/ and cegis.runtime in runtime/.

The subpackages are found here so that a new folder never needs listing by hand.
"""

from setuptools import find_packages, setup


def _packages() -> list[str]:
    packages = ["cegis", *(f"cegis.{p}" for p in find_packages("cegis"))]
    for half in ("lang", "runtime"):
        packages += [f"cegis.{half}", *(f"cegis.{half}.{p}" for p in find_packages(half))]
    return packages


setup(packages=_packages())
