# The weed mission planner: web app, API and 3D replay (proxied by the app) on port 8000.
# The image installs with the README's own commands (make install, the first half of `make run`:
# pip install -e . into .venv, then npm ci), so the container runs what a checkout runs.
FROM python:3.11-slim

# make drives the install, node/npm fetch the browser UI's third-party modules, gcc compiles
# the simulator's hot path (mypyc, setup.py; without it the image would run plain Python, 5x slower).
RUN apt-get update \
    && apt-get install -y --no-install-recommends make nodejs npm gcc libc6-dev \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /app
COPY . .
RUN make install

# Run as an unprivileged user; the data folder is a volume it owns.
RUN useradd --create-home --uid 1000 weed \
    && mkdir -p /data && chown weed:weed /data
USER weed

ENV WEED_PORT=8000 \
    WEED_REPLAY_PORT=8080 \
    WEED_DATA_DIR=/data
VOLUME ["/data"]
EXPOSE 8000

HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["/app/.venv/bin/python", "-c", "import urllib.request as u; u.urlopen('http://127.0.0.1:8000/api/health', timeout=4)"]

CMD ["/app/.venv/bin/weed", "serve", "--host", "0.0.0.0", "--data", "/data"]
