# docker compose up: the web app, its API and the 3D replay on http://127.0.0.1:8000/.
# The port is published on the host's loopback only; set WEED_PUBLISH_ADDR=0.0.0.0 to reach
# it from other machines. Inside the container the app binds every interface, so sign-in is
# always required: set WEED_AUTH_TOKEN, or read the token generated at first start from
# `docker compose logs weed` (kept in the volume as /data/auth-token). The 3D replay listens
# on the container's loopback and is reached through the app, behind the same sign-in.
#
# Campaigns on a Dask cluster (profile "cluster"): a scheduler and workers from the same image,
#   WEED_DASK_SCHEDULER=tcp://dask-scheduler:8786 docker compose --profile cluster up -d \
#     --scale dask-worker=4
# points the app at the scheduler. The scheduler runs whatever pickled code a client sends, so
# it is never published: it listens on the compose network only, whatever WEED_PUBLISH_ADDR
# says. Campaigns from the command line run inside the app's container:
#   docker compose exec weed /app/.venv/bin/weed campaign MISSION --scheduler tcp://dask-scheduler:8786
name: weed

services:
  weed:
    build: .
    image: weed-mission-planner:latest
    command: ["/app/.venv/bin/weed", "serve", "--host", "0.0.0.0", "--data", "/data"]
    ports:
      - "${WEED_PUBLISH_ADDR:-127.0.0.1}:8000:8000"  # web app, API and 3D replay
    environment:
      WEED_PORT: "8000"
      WEED_REPLAY_PORT: "8080"
      WEED_DATA_DIR: /data
      WEED_WORKERS: "${WEED_WORKERS:-2}"  # simulation worker processes
      WEED_QUEUE_SIZE: "${WEED_QUEUE_SIZE:-8}"  # runs queued or running at once
      WEED_IMPORT_WORKERS: "${WEED_IMPORT_WORKERS:-2}"  # imports (logs, bags, packs) at once
      WEED_IMPORT_CPU_S: "${WEED_IMPORT_CPU_S:-120}"  # CPU seconds one import may use
      WEED_IMPORT_MEMORY_BYTES: "${WEED_IMPORT_MEMORY_BYTES:-2147483648}"  # memory of one import
      WEED_TILE_URL: "${WEED_TILE_URL:-}"  # online imagery template; empty: offline map
      # The UI's "Open 3D replay" link: this app route sends the browser on to the replay.
      WEED_REPLAY_URL: "${WEED_REPLAY_URL:-/api/runs/{run_id}/replay}"
      WEED_AUTH_TOKEN: "${WEED_AUTH_TOKEN:-}"  # empty: generated at first start
      WEED_READ_TOKEN: "${WEED_READ_TOKEN:-}"  # optional read-only token (dashboards)
      # The names users reach the app by (e.g. weed.lan,192.168.1.20); others get 421.
      WEED_ALLOWED_HOSTS: "${WEED_ALLOWED_HOSTS:-}"
      WEED_PUBLIC_URL: "${WEED_PUBLIC_URL:-}"  # e.g. https://weed.example.org behind a proxy
      # Proxies whose X-Forwarded-For is believed (sign-in throttling keys on it); empty: none.
      WEED_TRUSTED_PROXIES: "${WEED_TRUSTED_PROXIES:-}"
      WEED_LOAD_EXAMPLES: "${WEED_LOAD_EXAMPLES:-true}"  # load missions/ on first start
      # Campaigns on Dask when set (tcp://dask-scheduler:8786 with the cluster profile).
      WEED_DASK_SCHEDULER: "${WEED_DASK_SCHEDULER:-}"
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

  dask-scheduler:
    profiles: [cluster]
    image: weed-mission-planner:latest
    build: .
    command:
      - /app/.venv/bin/dask
      - scheduler
      - --host
      - 0.0.0.0
      - --port
      - "8786"
      - --no-dashboard
    # No ports: reached by the app and the workers on the compose network only (see the top).
    expose:
      - "8786"
    restart: "unless-stopped"

  dask-worker:
    # Scale with `--scale dask-worker=N`; each container runs DASK_WORKER_PROCESSES processes
    # of one thread (a simulation holds the GIL, so threads would not add throughput).
    profiles: [cluster]
    image: weed-mission-planner:latest
    build: .
    command:
      - /app/.venv/bin/dask
      - worker
      - tcp://dask-scheduler:8786
      - --nworkers
      - "${DASK_WORKER_PROCESSES:-1}"
      - --nthreads
      - "1"
      - --no-dashboard
      - --local-directory
      - /tmp/dask-worker
    depends_on:
      - dask-scheduler
    restart: "unless-stopped"

volumes:
  weed-data:
