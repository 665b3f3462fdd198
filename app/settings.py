"""Service settings: one pydantic-settings class, read from ``WEED_*`` environment variables."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field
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
    max_log_upload_bytes: int = Field(
        512 * 1024 * 1024, gt=0, description="largest MCAP log upload, bytes"
    )
    queue_size: int = Field(8, ge=1, le=1000, description="runs waiting or running at once")
    workers: int = Field(2, ge=1, le=64, description="simulation worker processes")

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

    static_dir: Path = Field(REPO_ROOT / "static", description="the browser UI")
    node_modules_dir: Path = Field(REPO_ROOT / "node_modules", description="npm packages")
    examples_dir: Path = Field(REPO_ROOT / "missions", description="example missions to seed")
    load_examples: bool = Field(True, description="load the example missions on first start")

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

    def resolved_replay_url(self) -> str:
        """The replay URL the browser should open."""
        if self.replay_url:
            return self.replay_url
        host = "127.0.0.1" if self.host in ("0.0.0.0", "::", "") else self.host
        return f"http://{host}:{self.replay_port}"
