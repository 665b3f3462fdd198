"""Service settings: one pydantic-settings class, read from ``WEED_*`` environment variables."""

from __future__ import annotations

import ipaddress
from pathlib import Path

from pydantic import Field, SecretStr, field_validator, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

# The repository root when running from a checkout (``pip install -e .``): static/, missions/
# and node_modules/ live beside app/.
REPO_ROOT = Path(__file__).resolve().parent.parent


class Settings(BaseSettings):
    """Everything the web service can be told; ``WEED_PORT=9000`` sets ``port`` and so on."""

    model_config = SettingsConfigDict(env_prefix="WEED_", extra="ignore", frozen=True)

    host: str = Field("127.0.0.1", description="interface to bind; loopback unless told")
    port: int = Field(8000, ge=0, le=65535)
    data_dir: Path = Field(Path("data"), description="SQLite store and run logs live here only")

    max_body_bytes: int = Field(
        8 * 1024 * 1024, gt=0, description="largest JSON request body (a mission), bytes"
    )
    max_mission_upload_bytes: int = Field(
        16 * 1024 * 1024, gt=0, description="largest mission file upload, bytes"
    )
    max_mission_json_bytes: int = Field(
        3 * 1024 * 1024,
        gt=0,
        description="largest stored mission (compact JSON), bytes: see app.limits",
    )
    max_log_upload_bytes: int = Field(
        512 * 1024 * 1024, gt=0, description="largest MCAP log upload, bytes"
    )
    header_timeout_s: float = Field(
        10.0, gt=0, le=3600, description="a request's headers must be in within this, seconds"
    )
    body_timeout_s: float = Field(
        30.0, gt=0, le=3600, description="a request body that stalls this long is dropped, s"
    )
    keep_alive_timeout_s: float = Field(
        5.0, gt=0, le=3600, description="idle keep-alive connections close after this, s"
    )
    max_connections_per_client: int = Field(
        64, ge=1, le=100_000, description="open connections one client address may hold"
    )
    queue_size: int = Field(8, ge=1, le=1000, description="runs waiting or running at once")
    parse_workers: int = Field(
        2, ge=1, le=32, description="processes that parse and validate uploads off the event loop"
    )
    workers: int = Field(2, ge=1, le=64, description="simulation worker processes")
    import_workers: int = Field(
        2, ge=1, le=32, description="imports (logs, bags, tile packs) read at once (app.importpool)"
    )
    import_waiting: int = Field(
        8, ge=0, le=1000, description="imports that may wait for a worker; beyond: 503"
    )
    import_cpu_s: int = Field(
        120, ge=1, le=3600, description="CPU seconds one import may use before it is refused"
    )
    import_memory_bytes: int = Field(
        2 * 1024**3,
        ge=256 * 1024**2,
        description="memory (address space beyond the worker's own) one import may use, bytes",
    )
    fast_reads: bool = Field(
        True,
        description="answer the polled reads from memory ahead of FastAPI (app.hotreads) and "
        "write the access log in batches (app.accesslog); off only to measure what they save",
    )

    campaign_max_runs: int = Field(
        5000, ge=1, le=100_000, description="most runs one campaign may ask for"
    )
    campaigns_at_once: int = Field(
        2, ge=1, le=64, description="campaigns queued or running at once"
    )
    campaign_workers: int = Field(
        0, ge=0, le=256, description="processes of the local campaign engine; 0: `workers`"
    )
    dask_scheduler: str = Field(
        "", description="run campaigns on this Dask scheduler (tcp://host:8786); empty: local"
    )

    plans_at_once: int = Field(
        2, ge=1, le=16, description="plans being made at once (each in a process of its own)"
    )

    job_task: str = Field(
        "app.worker:simulate",
        description="the job a run executes, 'module:function' (fn(spec, progress, cancel))",
    )

    tiles: str = Field(
        "", description="offline imagery packs (MBTiles, PMTiles), separated by ',' or os.pathsep"
    )
    max_tile_upload_bytes: int = Field(
        2 * 1024 * 1024 * 1024, gt=0, description="largest imagery pack upload, bytes"
    )
    tile_url: str = Field("", description="online imagery template, e.g. https://.../{z}/{x}/{y}")
    replay_port: int = Field(8080, ge=1, le=65535, description="port of the 3D replay (viser)")
    replay_url: str = Field("", description="full replay URL; empty: http://<host>:<replay_port>")

    # Access control (app/access.py): on whenever a token is set or the bind is not loopback.
    auth_token: SecretStr = Field(
        SecretStr(""), description="full-access token; empty on a non-loopback bind: generated"
    )
    read_token: SecretStr = Field(SecretStr(""), description="read-only token (GET/HEAD only)")
    allowed_hosts: str = Field(
        "", description="extra accepted Host names, comma-separated ('*': any; not advised)"
    )
    public_url: str = Field(
        "", description="the address users open, e.g. https://weed.example.org behind a proxy"
    )
    session_hours: float = Field(12.0, gt=0, le=24 * 30, description="browser sign-in lifetime")
    trusted_proxies: str = Field(
        "",
        description="addresses or networks of reverse proxies whose X-Forwarded-For and "
        "X-Forwarded-Proto are believed, comma-separated (e.g. 127.0.0.1 for an nginx on this "
        "machine); empty: none, the peer's own address counts",
    )

    static_dir: Path = Field(REPO_ROOT / "static", description="the browser UI")
    node_modules_dir: Path = Field(REPO_ROOT / "node_modules", description="npm packages")
    examples_dir: Path = Field(REPO_ROOT / "missions", description="example missions to seed")
    load_examples: bool = Field(True, description="load the example missions on first start")

    @field_validator("trusted_proxies")
    @classmethod
    def _proxy_addresses(cls, value: str) -> str:
        """Refuse a trusted proxy that is not an IP address or network (a name would not match)."""
        for part in (p.strip() for p in value.split(",")):
            if not part:
                continue
            try:
                ipaddress.ip_network(part, strict=False)
            except ValueError:
                raise ValueError(
                    f"WEED_TRUSTED_PROXIES: {part!r} is not an IP address or network "
                    "(e.g. 127.0.0.1, 10.0.0.0/8)"
                ) from None
        return value

    @model_validator(mode="after")
    def _sizes_round_trip(self) -> Settings:
        """Refuse limits under which a stored mission could not be saved or imported again."""
        # Measured worst cases: an indented PUT body is up to ~2.3 times the stored JSON, a
        # QGC plan export (one indented item per waypoint) up to ~4.2 times.
        if 2 * self.max_body_bytes < 5 * self.max_mission_json_bytes:
            raise ValueError("max_body_bytes must be at least 2.5 times max_mission_json_bytes")
        if self.max_mission_upload_bytes < 5 * self.max_mission_json_bytes:
            raise ValueError(
                "max_mission_upload_bytes must be at least 5 times max_mission_json_bytes"
            )
        return self

    @property
    def db_path(self) -> Path:
        """The SQLite file."""
        return self.data_dir / "weed.sqlite3"

    @property
    def runs_dir(self) -> Path:
        """Where run logs (MCAP) are written."""
        return self.data_dir / "runs"

    @property
    def tiles_dir(self) -> Path:
        """Where uploaded imagery packs are kept."""
        return self.data_dir / "tiles"

    def resolved_replay_url(self, port: int | None = None) -> str:
        """The replay URL the browser should open; ``port`` is where the replay really listens.

        viser takes the next free port when ``replay_port`` is busy, so the running server's
        port (when known) wins over the configured one.
        """
        if self.replay_url:
            return self.replay_url
        host = "127.0.0.1" if self.host in ("0.0.0.0", "::", "") else self.host
        return f"http://{host}:{self.replay_port if port is None else port}"
