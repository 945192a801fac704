"""mantagrid: modular soft manipulation surfaces in simulation and on hardware."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("mantagrid")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
