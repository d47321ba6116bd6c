"""Build steps that pyproject.toml cannot declare: the compiled phase-plane core, and the shipped
models and examples carried inside the wheel.

The metadata is in pyproject.toml. The core, ``redundant_toc/_core.pyx``, is translated by
Cython and compiled by the system's C compiler at install time (``pip install .`` or ``-e .``);
nothing is compiled when the package runs.
"""

import shutil
from pathlib import Path

from Cython.Build import cythonize
from setuptools import Extension, setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent


class BuildPyWithData(build_py):
    """build_py that also copies models/ and examples/ (at the top of the repository) into the
    package as ``redundant_toc/_data`` (found there by :mod:`redundant_toc.resources`)."""

    def run(self) -> None:
        super().run()
        if self.editable_mode:  # an editable install reads them from the checkout
            return
        for name in ("models", "examples"):
            target = Path(self.build_lib) / "redundant_toc" / "_data" / name
            if target.exists():
                shutil.rmtree(target)
            shutil.copytree(HERE / name, target)


core = Extension(
    "redundant_toc._core",
    ["redundant_toc/_core.pyx"],
    extra_compile_args=["-O3"],
)

setup(
    ext_modules=cythonize([core], language_level=3, quiet=True),
    cmdclass={"build_py": BuildPyWithData},
)
