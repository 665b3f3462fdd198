"""rosbag2 bag folders: every file ``metadata.yaml`` lists, in order, whatever the storage.

A bag is split into several files when ``ros2 bag record --max-bag-size`` (or ``-duration``)
is set; its ``metadata.yaml`` lists them in ``relative_file_paths``, and a log is all of them.
MCAP storage goes through our guarded reader file by file
(:func:`~weed_core.runlog.foreign.sources.ros2_mcap_files`); SQLite storage through
``rosbags``, which reads the files the metadata lists. A file-compressed bag
(``compression_mode: FILE``, zstd: each file is ``NAME.zstd``) is first inflated into a work
folder, its total size checked against the caller's cap and each file's inflation against the
zip reader's ratio (``MAX_RATIO``) while it is written (rosbags would inflate it without a
limit); a message-compressed bag is refused with the fix.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from weed_core.runlog.errors import LogTooLargeError, RunLogError
from weed_core.runlog.foreign import sources
from weed_core.runlog.foreign.safezip import MAX_RATIO
from weed_core.runlog.foreign.sources import Collected

_PIECE = 1 << 20


@dataclass(frozen=True)
class BagMetadata:
    """What a rosbag2 ``metadata.yaml`` says about its files."""

    doc: dict[str, Any]  # the whole document, as loaded
    files: list[str]  # relative_file_paths, plain names, in order
    storage: str  # storage_identifier: "sqlite3", "mcap"
    compression_mode: str  # "", "file" or "message"
    compression_format: str  # "" or "zstd"
    ros_distro: str  # "" before Iron


def parse_metadata(shown: str, text: str) -> BagMetadata:
    """Parse a ``metadata.yaml``, refusing file names that leave the bag's folder."""
    from ruamel.yaml import YAML
    from ruamel.yaml.error import YAMLError

    try:
        doc = YAML(typ="safe").load(text)
        info = doc["rosbag2_bagfile_information"]
        names = info["relative_file_paths"]
    except (YAMLError, KeyError, TypeError) as exc:
        raise RunLogError(shown, f"metadata.yaml is not a rosbag2 metadata file: {exc}") from exc
    if not isinstance(names, list) or not names:
        raise RunLogError(shown, "metadata.yaml lists no relative_file_paths")
    for n in names:
        if not isinstance(n, str) or "/" in n or "\\" in n or n in ("", ".", ".."):
            raise RunLogError(shown, f"metadata.yaml file name {n!r} is not a plain file name")

    def text_of(key: str) -> str:
        value = info.get(key)
        return str(value).strip() if value is not None else ""

    mode = text_of("compression_mode").lower()
    return BagMetadata(
        doc=doc,
        files=names,
        storage=text_of("storage_identifier") or "sqlite3",
        compression_mode="" if mode == "none" else mode,
        compression_format=text_of("compression_format").lower(),
        ros_distro=text_of("ros_distro"),
    )


def read_folder(
    shown: str,
    folder: Path,
    wanted: dict[str, str],
    max_bytes: int,
    work_dir: Path,
    typestore: str | None = None,
) -> Collected:
    """Read a rosbag2 folder: every file its ``metadata.yaml`` lists, in order.

    ``work_dir`` (an empty folder the caller removes) takes a file-compressed bag's inflated
    files; ``typestore`` is the user's choice for a bag without stored definitions.
    """
    meta_path = folder / "metadata.yaml"
    if not meta_path.is_file():
        raise RunLogError(shown, f"not a rosbag2 folder: no metadata.yaml ({_holds(folder)})")
    meta = parse_metadata(shown, meta_path.read_text(errors="replace"))
    missing = [n for n in meta.files if not (folder / n).is_file()]
    if missing:
        raise RunLogError(
            shown,
            f"metadata.yaml lists {len(meta.files)} files and {', '.join(missing)} "
            f"{'is' if len(missing) == 1 else 'are'} missing ({_holds(folder)})",
        )
    if meta.compression_mode == "message":
        raise RunLogError(
            shown,
            "message-compressed rosbag2 bags (compression_mode MESSAGE) are not read: "
            "run `ros2 bag decompress` first",
        )
    if meta.compression_mode:
        if meta.compression_mode != "file" or meta.compression_format != "zstd":
            raise RunLogError(
                shown,
                f"rosbag2 compression {meta.compression_mode!r} / {meta.compression_format!r} "
                "is not read (only zstd file compression): run `ros2 bag decompress` first",
            )
        folder, meta = _inflate(shown, folder, meta, work_dir / "inflated", max_bytes)
    if meta.storage == "mcap":  # our guarded reader, not rosbags' own
        paths = [str(folder / n) for n in meta.files]
        return sources.ros2_mcap_files(paths, shown, wanted, max_bytes, typestore)
    if meta.storage != "sqlite3":
        raise RunLogError(shown, f"rosbag2 storage {meta.storage!r} is not read (sqlite3, mcap)")
    return sources.rosbags_log(
        folder,
        shown,
        wanted,
        "rosbag2-sqlite",
        typestore=typestore,
        ros_distro=meta.ros_distro,
    )


def _holds(folder: Path) -> str:
    """Describe what a folder holds, for messages (ten names at most)."""
    names = sorted(p.name for p in folder.iterdir())
    more = f" and {len(names) - 10} more" if len(names) > 10 else ""
    return f"the folder holds {', '.join(names[:10]) or 'nothing'}{more}"


def _inflate(
    shown: str, folder: Path, meta: BagMetadata, dest: Path, max_bytes: int
) -> tuple[Path, BagMetadata]:
    """Inflate a zstd file-compressed bag into ``dest``; return the folder and its metadata.

    The inflated files lose their ``.zstd`` suffix and the metadata written beside them says
    they are not compressed, so either storage reads them as a plain bag.
    """
    import zstandard
    from ruamel.yaml import YAML

    dest.mkdir(parents=True)
    names: list[str] = []
    total = 0
    for name in meta.files:
        plain = name[: -len(".zstd")] if name.endswith(".zstd") else f"{name}.plain"
        limit = max((folder / name).stat().st_size, 1) * MAX_RATIO
        n = 0
        try:
            with (
                (folder / name).open("rb") as raw,
                zstandard.ZstdDecompressor().stream_reader(raw) as inp,
                (dest / plain).open("wb") as out,
            ):
                while piece := inp.read(_PIECE):
                    n += len(piece)
                    total += len(piece)
                    if n > limit and n > _PIECE:
                        raise RunLogError(
                            shown,
                            f"{name} inflates more than {MAX_RATIO} times its stored size "
                            "(a zstd bomb?)",
                        )
                    if total > max_bytes:
                        raise LogTooLargeError(shown, "the bag's inflated files", total, max_bytes)
                    out.write(piece)
        except zstandard.ZstdError as exc:
            raise RunLogError(shown, f"{name}: not zstd data: {exc}") from exc
        names.append(plain)
    doc = meta.doc
    info = dict(doc["rosbag2_bagfile_information"])
    info.update(relative_file_paths=names, compression_mode="", compression_format="")
    files = info.get("files")
    if isinstance(files, list):  # rosbag2 v5+: per-file entries name the files too
        renamed = {a: b for a, b in zip(meta.files, names, strict=True)}
        info["files"] = [
            {**f, "path": renamed.get(str(f.get("path")), f.get("path"))}
            if isinstance(f, dict)
            else f
            for f in files
        ]
    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    with (dest / "metadata.yaml").open("w") as f:
        yaml.dump({"rosbag2_bagfile_information": info}, f)
    return dest, BagMetadata(
        doc={"rosbag2_bagfile_information": info},
        files=names,
        storage=meta.storage,
        compression_mode="",
        compression_format="",
        ros_distro=meta.ros_distro,
    )
