"""Debian's Chromium for the browser tests and the UI bench: where it is and how it starts."""

from __future__ import annotations

CHROMIUM = "/usr/bin/chromium"

# Headless in a container: no sandbox or GPU, and no background traffic (updates, sync, QUIC)
# competing with what a test measures.
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]

# The 3D replay draws with WebGL: SwiftShader renders it on the CPU.
WEBGL_ARGS = [*CHROMIUM_ARGS, "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
