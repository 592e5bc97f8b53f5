"""enginemount: engine vibration on nonlinear hydraulic engine mounts."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("enginemount")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0+unknown"
