"""The engine plugin's library: where it is and loading it into MuJoCo.

``plugin_library()`` is the path of the shared library that registers the
MuJoCo engine plugin ``dssa.damper`` (``_native/dssa_plugin.c``); ``load()``
loads it into this process with ``mujoco.mj_loadPluginLibrary`` (once;
``import dssa_mujoco`` does it).  Any other host loads the same file: a C
program with ``mj_loadPluginLibrary``, MuJoCo's ``simulate`` from its plugin
folder (``docs/plugin.md``).
"""

from __future__ import annotations

import ctypes
import functools

import mujoco

from ..damper._core import library_path

PLUGIN_NAME = 'dssa.damper'


def plugin_library() -> str:
    """The path of the plugin's shared library."""
    return str(library_path('_plugin'))


@functools.cache
def load() -> ctypes.CDLL:
    """Loads the plugin into MuJoCo (once per process); its C functions."""
    path = plugin_library()
    mujoco.mj_loadPluginLibrary(path)
    lib = ctypes.CDLL(path)      # the same handle: dlopen counts references
    lib.dssa_plugin_attribute.restype = ctypes.c_char_p
    lib.dssa_plugin_attribute.argtypes = [ctypes.c_int]
    if lib.dssa_plugin_slot() < 0:
        raise ImportError(f'{path} did not register the MuJoCo plugin {PLUGIN_NAME}')
    return lib


def slot() -> int:
    """The plugin's slot in MuJoCo's plugin table (``mjModel.plugin`` values)."""
    return load().dssa_plugin_slot()


@functools.cache
def attributes() -> tuple[str, ...]:
    """The names of the plugin's configuration attributes, in MuJoCo's order."""
    lib = load()
    return tuple(lib.dssa_plugin_attribute(i).decode() for i in range(lib.dssa_plugin_nattribute()))


@functools.cache
def block_size() -> int:
    """Numbers of ``plugin_state`` per damper."""
    return load().dssa_plugin_block_size()


def instance_config(model: mujoco.MjModel, instance: int) -> dict[str, str]:
    """The configuration an instance was compiled with: attribute -> value (given ones)."""
    start = int(model.plugin_attradr[instance])
    end = (int(model.plugin_attradr[instance + 1]) if instance + 1 < model.nplugin
           else int(model.npluginattr))
    raw = bytes(model.plugin_attr[start:end])
    values = raw.split(b'\0')[:len(attributes())]
    return {k: v.decode() for k, v in zip(attributes(), values) if v}
