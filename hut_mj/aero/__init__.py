"""The ``hut.aero`` aerodynamic engine plugin: its C source, build, and NumPy reference."""

from hut_mj.aero.build import PLUGIN_NAME, PluginBuildError, load

__all__ = ["PLUGIN_NAME", "PluginBuildError", "load"]
