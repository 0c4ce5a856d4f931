"""Builds the confmap._confmap extension with the project's CMake build (only that target: no
tests, benchmarks or command-line tool) for the Python running pip. Extra CMake flags come from
the CONFMAP_CMAKE_ARGS environment variable, e.g. CONFMAP_CMAKE_ARGS="-DCONFMAP_WITH_TORCH=ON"
for the RAFT-Stereo matcher (off by default here: libtorch makes the build much longer)."""

import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = Path(self.build_temp).resolve() / "cmake"
        build.mkdir(parents=True, exist_ok=True)
        configure = [
            "cmake", "-S", str(ROOT), "-B", str(build),
            "-DCMAKE_BUILD_TYPE=Release",
            "-DCONFMAP_WITH_PYTHON=ON",
            "-DCONFMAP_BUILD_TESTS=OFF",
            "-DCONFMAP_BUILD_BENCH=OFF",
            "-DCONFMAP_WITH_TORCH=OFF",
            f"-DPython_EXECUTABLE={sys.executable}",
            *shlex.split(os.environ.get("CONFMAP_CMAKE_ARGS", "")),
        ]
        subprocess.run(configure, check=True)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL") or str(os.cpu_count() or 1)
        subprocess.run(["cmake", "--build", str(build), "--target", "_confmap", "-j", jobs], check=True)
        built = sorted((build / "python" / "confmap").glob("_confmap*.so"))
        if not built:
            raise RuntimeError(f"the CMake build left no _confmap*.so in {build / 'python' / 'confmap'}")
        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[0], target)


setup(
    package_dir={"": "python"},
    packages=["confmap"],
    package_data={"confmap": ["*.pyi", "py.typed"]},
    ext_modules=[Extension("confmap._confmap", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": "build-pip"}},
)
