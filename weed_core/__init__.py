"""weed_core: the weed robot and everything that runs without a web server.

Robot model and control (:mod:`weed_core.robot`), geodesy and missions, world and sensors,
estimation, navigation, the simulator and run logs. Nothing here imports FastAPI, viser or ``app``.
"""

__version__ = "0.1.0"
