"""Protobuf schemas of our topics, as the FileDescriptorSets an MCAP schema record carries.

The ``foxglove.*`` messages follow Foxglove's published field names and numbers (a test compares
them with the descriptors ``foxglove-sdk`` writes), restricted to the fields we use: Foxglove
decodes with the descriptor in the file, so a subset is fine. The ``weed.*`` messages are ours
(``docs/runlog.md``). Built with ``descriptor_pb2`` at import; nothing is generated or copied.
"""

from __future__ import annotations

from functools import cache

from google.protobuf import descriptor_pb2, timestamp_pb2  # type: ignore[import-untyped]

F = descriptor_pb2.FieldDescriptorProto
DOUBLE, STRING, UINT32, ENUM, MESSAGE, FIXED32 = (
    F.TYPE_DOUBLE,
    F.TYPE_STRING,
    F.TYPE_UINT32,
    F.TYPE_ENUM,
    F.TYPE_MESSAGE,
    F.TYPE_FIXED32,
)
TS = ".google.protobuf.Timestamp"
TIMESTAMP_FILE = "google/protobuf/timestamp.proto"

# (name, number, type, type_name or "", repeated, proto3 optional)
Field = tuple[str, int, int, str, bool, bool]


def _f(
    name: str, number: int, kind: int, type_name: str = "", rep: bool = False, opt: bool = False
) -> Field:
    return (name, number, kind, type_name, rep, opt)


# message name (in its package) -> fields, enums; file name; dependencies
_FOXGLOVE: dict[str, tuple[list[Field], dict[str, list[str]], list[str]]] = {
    "Vector3": ([_f("x", 1, DOUBLE), _f("y", 2, DOUBLE), _f("z", 3, DOUBLE)], {}, []),
    "Quaternion": (
        [_f("x", 1, DOUBLE), _f("y", 2, DOUBLE), _f("z", 3, DOUBLE), _f("w", 4, DOUBLE)],
        {},
        [],
    ),
    "Pose": (
        [
            _f("position", 1, MESSAGE, ".foxglove.Vector3"),
            _f("orientation", 2, MESSAGE, ".foxglove.Quaternion"),
        ],
        {},
        ["Vector3", "Quaternion"],
    ),
    "PoseInFrame": (
        [
            _f("timestamp", 1, MESSAGE, TS),
            _f("frame_id", 2, STRING),
            _f("pose", 3, MESSAGE, ".foxglove.Pose"),
        ],
        {},
        ["Pose"],
    ),
    "FrameTransform": (
        [
            _f("timestamp", 1, MESSAGE, TS),
            _f("parent_frame_id", 2, STRING),
            _f("child_frame_id", 3, STRING),
            _f("translation", 4, MESSAGE, ".foxglove.Vector3"),
            _f("rotation", 5, MESSAGE, ".foxglove.Quaternion"),
        ],
        {},
        ["Vector3", "Quaternion"],
    ),
    "FrameTransforms": (
        [_f("transforms", 1, MESSAGE, ".foxglove.FrameTransform", rep=True)],
        {},
        ["FrameTransform"],
    ),
    "LocationFix": (
        [
            _f("timestamp", 6, MESSAGE, TS),
            _f("frame_id", 7, STRING),
            _f("latitude", 1, DOUBLE),
            _f("longitude", 2, DOUBLE),
            _f("altitude", 3, DOUBLE),
            _f("position_covariance", 4, DOUBLE, rep=True),
            _f(
                "position_covariance_type",
                5,
                ENUM,
                ".foxglove.LocationFix.PositionCovarianceType",
            ),
            _f("heading", 10, DOUBLE, opt=True),
        ],
        {"PositionCovarianceType": ["UNKNOWN", "APPROXIMATED", "DIAGONAL_KNOWN", "KNOWN"]},
        [],
    ),
    "Log": (
        [
            _f("timestamp", 1, MESSAGE, TS),
            _f("level", 2, ENUM, ".foxglove.Log.Level"),
            _f("message", 3, STRING),
            _f("name", 4, STRING),
            _f("file", 5, STRING),
            _f("line", 6, FIXED32),
        ],
        {"Level": ["UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL"]},
        [],
    ),
    "GeoJSON": ([_f("geojson", 1, STRING)], {}, []),
}

_WEED: dict[str, tuple[list[Field], dict[str, list[str]], list[str]]] = {
    "ModuleStates": (
        [
            _f("timestamp", 1, MESSAGE, TS),
            _f("angles_rad", 2, DOUBLE, rep=True),
            _f("target_angles_rad", 3, DOUBLE, rep=True),
            _f("speeds_mps", 4, DOUBLE, rep=True),
        ],
        {},
        [],
    ),
    "WheelSpeeds": (
        [
            _f("timestamp", 1, MESSAGE, TS),
            _f("speeds_mps", 2, DOUBLE, rep=True),
            _f("vx_mps", 3, DOUBLE),
            _f("vy_mps", 4, DOUBLE),
            _f("w_radps", 5, DOUBLE),
            _f("slip_mps", 6, DOUBLE),
        ],
        {},
        [],
    ),
    "DriverTemperatures": (
        [
            _f("timestamp", 1, MESSAGE, TS),
            _f("temps_c", 2, DOUBLE, rep=True),
            _f("derate_factor", 3, DOUBLE),
            _f("speed_scale_k", 4, DOUBLE),
        ],
        {},
        [],
    ),
    "RobotStatus": (
        [_f("timestamp", 1, MESSAGE, TS), _f("route_index", 2, UINT32), _f("mode", 3, STRING)],
        {},
        [],
    ),
    "SonarRange": (
        [
            _f("timestamp", 1, MESSAGE, TS),
            _f("frame_id", 2, STRING),
            _f("index", 3, UINT32),
            _f("bearing_body_rad", 4, DOUBLE),
            _f("range_m", 5, DOUBLE, opt=True),
        ],
        {},
        [],
    ),
    "Compass": (
        [
            _f("timestamp", 1, MESSAGE, TS),
            _f("yaw_rad", 2, DOUBLE),
            _f("heading_deg", 3, DOUBLE),
            _f("gyro_radps", 4, DOUBLE),
        ],
        {},
        [],
    ),
    "Pose2": ([_f("x_m", 1, DOUBLE), _f("y_m", 2, DOUBLE), _f("yaw_rad", 3, DOUBLE)], {}, []),
    "CameraFrame": (
        [
            _f("timestamp", 1, MESSAGE, TS),
            _f("frame_id", 2, STRING),
            _f("pose", 3, MESSAGE, ".weed.Pose2"),
            _f("hfov_rad", 4, DOUBLE),
            _f("range_m", 5, DOUBLE),
            _f("scan_id", 6, STRING, opt=True),
            _f("targets", 7, STRING, rep=True),
        ],
        {},
        ["Pose2"],
    ),
}

_PACKAGES = {"foxglove": _FOXGLOVE, "weed": _WEED}


def _file(package: str, name: str) -> descriptor_pb2.FileDescriptorProto:
    fields, enums, deps = _PACKAGES[package][name]
    fd = descriptor_pb2.FileDescriptorProto(
        name=f"{package}/{name}.proto", package=package, syntax="proto3"
    )
    uses_ts = any(f[3] == TS for f in fields)
    fd.dependency.extend([f"{package}/{d}.proto" for d in deps] + ([TIMESTAMP_FILE] * uses_ts))
    msg = fd.message_type.add(name=name)
    for enum_name, values in enums.items():
        enum = msg.enum_type.add(name=enum_name)
        for i, value in enumerate(values):
            enum.value.add(name=value, number=i)
    for fname, number, kind, type_name, rep, opt in fields:
        field = msg.field.add(
            name=fname,
            number=number,
            type=kind,
            label=F.LABEL_REPEATED if rep else F.LABEL_OPTIONAL,
        )
        if type_name:
            field.type_name = type_name
        if opt:
            # proto3 `optional`: a synthetic oneof gives the field presence
            field.proto3_optional = True
            field.oneof_index = len(msg.oneof_decl)
            msg.oneof_decl.add(name=f"_{fname}")
    return fd


def _collect(package: str, name: str, out: dict[str, descriptor_pb2.FileDescriptorProto]) -> None:
    fd = _file(package, name)
    for dep in _PACKAGES[package][name][2]:
        _collect(package, dep, out)
    if any(f[3] == TS for f in _PACKAGES[package][name][0]) and TIMESTAMP_FILE not in out:
        ts = descriptor_pb2.FileDescriptorProto()
        timestamp_pb2.DESCRIPTOR.CopyToProto(ts)
        out[TIMESTAMP_FILE] = ts
    out.setdefault(fd.name, fd)


@cache
def file_descriptor_set(schema_name: str) -> bytes:
    """Return the serialized FileDescriptorSet of ``foxglove.X`` or ``weed.X``."""
    package, _, name = schema_name.partition(".")
    if package not in _PACKAGES or name not in _PACKAGES[package]:
        raise KeyError(f"no protobuf schema named {schema_name!r}")
    files: dict[str, descriptor_pb2.FileDescriptorProto] = {}
    _collect(package, name, files)
    fds = descriptor_pb2.FileDescriptorSet()
    fds.file.extend(files.values())
    data: bytes = fds.SerializeToString()
    return data
