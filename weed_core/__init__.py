"""weed_core: the weed robot and everything that runs without a web server.

Robot model and control (:mod:`weed_core.robot`), geodesy and missions, world and sensors,
estimation, navigation, the simulator and run logs. Nothing here imports FastAPI, viser or ``app``.

The simulator's hot path is compiled by mypyc at install time; :mod:`weed_core._native` decides
here, before any other module loads, whether the compiled build or the plain-Python sources run.
"""

from weed_core import _native

__version__ = "0.1.0"

_native.choose()
