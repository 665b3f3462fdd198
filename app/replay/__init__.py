"""The 3D replay: runs in the mission's local ENU frame, served by viser.

- :class:`ReplayServer`: one viser server, several runs, a scene and timeline per browser tab.
- :func:`start_replay_server`: what the web app calls at startup.
- :func:`record_replay`, :func:`replay_html`, :func:`write_replay_file`: self-contained files
  that play without a server.
"""

from app.replay.export import record_replay, replay_html, write_replay_file
from app.replay.model import ReplayRun, prepare_run
from app.replay.server import ReplayServer
from app.replay.service import replay_url, start_replay_server

__all__ = [
    "ReplayRun",
    "ReplayServer",
    "prepare_run",
    "record_replay",
    "replay_html",
    "replay_url",
    "start_replay_server",
    "write_replay_file",
]
