"""The compiled core: the damper's physics and the MuJoCo engine plugin.

Two shared libraries, built with setuptools' ``Extension`` against the
headers and ``libmujoco`` of the ``mujoco`` wheel (a build requirement):

* ``dssa_mujoco/_native/_core*.so``: the physics alone (no MuJoCo), which
  the Python package calls through ctypes (``dssa_mujoco.damper._core``);
* ``dssa_mujoco/_native/_plugin*.so``: the same physics, the engine plugin
  ``dssa.damper`` (loaded with ``mj_loadPluginLibrary``) and the stepping
  loop of a vehicle on its road (``dssa_rig.c``).

Neither is a Python extension module: they export C functions only.  The
bundled models and scenarios go into the wheel under ``dssa_mujoco/_data``.
"""

import glob
import os
import shutil
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

NATIVE = 'dssa_mujoco/_native'
CORE = [f'{NATIVE}/dssa_core.c', f'{NATIVE}/dssa_params.c']
FLAGS = ['-O3', '-std=c11', '-fvisibility=hidden', '-fno-semantic-interposition', '-ffp-contract=off',
         '-fno-math-errno',
         '-D_GNU_SOURCE']


def mujoco_paths():
    """(include folder, folder of libmujoco, its file name) of the installed wheel."""
    import mujoco
    here = os.path.dirname(mujoco.__file__)
    for pattern in ('libmujoco.so.*', 'libmujoco*.dylib', 'mujoco.lib'):
        found = sorted(glob.glob(os.path.join(here, pattern)))
        if found:
            return os.path.join(here, 'include'), here, os.path.basename(found[0])
    raise RuntimeError(f'libmujoco not found in {here}')


class BuildNative(build_ext):
    """Plain shared libraries: no Python module init, no Python symbols."""

    def get_export_symbols(self, ext):
        return ext.export_symbols

    def build_extension(self, ext):
        if ext.name.endswith('_plugin'):
            include, libdir, libname = mujoco_paths()
            ext.include_dirs.append(include)
            ext.library_dirs.append(libdir)
            if sys.platform.startswith('linux'):
                # libmujoco by its soname: the copy the mujoco package has loaded
                # serves it; from a wheel install, also found beside the package.
                ext.extra_link_args += [f'-l:{libname}', "-Wl,-rpath,$ORIGIN/../../mujoco"]
            elif sys.platform == 'darwin':
                ext.extra_link_args += [os.path.join(libdir, libname),
                                        '-Wl,-rpath,@loader_path/../../mujoco']
            else:
                ext.libraries.append('mujoco')
        super().build_extension(ext)


class BuildPy(build_py):
    """Copies the bundled models and scenarios into the package."""

    def run(self):
        super().run()
        for name in ('models', 'scenarios'):
            target = os.path.join(self.build_lib, 'dssa_mujoco', '_data', name)
            shutil.rmtree(target, ignore_errors=True)
            shutil.copytree(name, target)


libm = [] if sys.platform == 'win32' else ['m']
flags = [] if sys.platform == 'win32' else FLAGS
setup(
    ext_modules=[
        Extension('dssa_mujoco._native._core', CORE, extra_compile_args=flags,
                  libraries=libm),
        Extension('dssa_mujoco._native._plugin', CORE + [f'{NATIVE}/dssa_plugin.c', f'{NATIVE}/dssa_rig.c'],
                  extra_compile_args=flags, libraries=libm),
    ],
    cmdclass={'build_ext': BuildNative, 'build_py': BuildPy},
)
