# docker compose up: the web app on http://127.0.0.1:8000/ and its 3D replay on port 8080.
# Both ports are published on the host's loopback only; set WEED_PUBLISH_ADDR=0.0.0.0 to
# reach them from other machines. The replay link the app hands out uses the host name the
# browser used and the container's replay port, so keep host and container ports equal.
name: weed

services:
  weed:
    build: .
    image: weed-mission-planner:latest
    command: ["/app/.venv/bin/weed", "serve", "--host", "0.0.0.0", "--data", "/data"]
    ports:
      - "${WEED_PUBLISH_ADDR:-127.0.0.1}:8000:8000"  # web app and API
      - "${WEED_PUBLISH_ADDR:-127.0.0.1}:8080:8080"  # 3D replay (viser)
    environment:
      WEED_PORT: "8000"
      WEED_REPLAY_PORT: "8080"
      WEED_DATA_DIR: /data
      WEED_WORKERS: "${WEED_WORKERS:-2}"  # simulation worker processes
      WEED_QUEUE_SIZE: "${WEED_QUEUE_SIZE:-8}"  # runs queued or running at once
      WEED_TILE_URL: "${WEED_TILE_URL:-}"  # online imagery template; empty: offline map
      # The UI's "Open 3D replay" link: this app route sends the browser on to the replay.
      WEED_REPLAY_URL: "${WEED_REPLAY_URL:-/api/runs/{run_id}/replay}"
      WEED_LOAD_EXAMPLES: "${WEED_LOAD_EXAMPLES:-true}"  # load missions/ on first start
    volumes:
      - weed-data:/data  # SQLite store and run logs survive the container
    healthcheck:
      test:
        - CMD
        - /app/.venv/bin/python
        - -c
        - "import urllib.request as u; u.urlopen('http://127.0.0.1:8000/api/health', timeout=4)"
      interval: 30s
      timeout: 5s
      retries: 3
      start_period: 20s
    restart: unless-stopped

volumes:
  weed-data:
