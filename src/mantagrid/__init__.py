"""mantagrid: modular soft manipulation surfaces in simulation and on hardware."""

from mantagrid._version import __version__

__all__ = ["__version__"]
