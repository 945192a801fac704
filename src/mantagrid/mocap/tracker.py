"""Object poses from OptiTrack Motive over NatNet, in the platform frame.

:class:`MocapTracker` wraps a :class:`~mantagrid.mocap.natnet.client.NatNetClient`
and turns the latest frame into one :class:`~mantagrid.platform.base.TrackedPose` per
object (the same shape the simulated tracker gives).

**Calibration.** A mocap position ``m`` becomes ``p = scale * C @ m + translation_m``.
``C`` is a proper rotation (orthonormal, determinant +1; a reflection is refused). The
default is Motive's Y-up frame to the platform's Z-up frame, a +90° rotation about x:
``x_p = x_m, y_p = -z_m, z_p = y_m``. Orientations are turned by the same change of axes,
``R_p = C R_m Cᵀ`` (quaternion: ``w`` unchanged, vector part ``C @ (qx, qy, qz)``), so the
body's own axes are relabelled like the world's: a rigid body that Motive reports as
identity (created level) reads identity on the platform, and a yaw about Motive's +Y reads
as the same yaw about the platform's +Z. Quaternions come out as (w, x, y, z), unit.

**Validity.** A pose is valid when its rigid body is in the latest frame, flagged tracked
(params bit 0) with a finite pose, and that frame arrived at most ``staleness_limit_s``
before ``now``. Otherwise it is invalid and carries the last tracked pose with that
sighting's timestamp (zeros, identity and timestamp 0 if the body was never tracked).
Timestamps are arrival times on the tracker's clock (``time.monotonic`` by default).
"""

from __future__ import annotations

import math
import socket
import time
from collections.abc import Callable, Mapping
from types import TracebackType
from typing import Any

import numpy as np
from pydantic import Field, ValidationError, field_validator, model_validator

from mantagrid.configuration import ConfigModel
from mantagrid.errors import ConfigError, HardwareConfigError, MocapError, NatNetError
from mantagrid.mocap.natnet.client import (
    NatNetClient,
    NatNetClientConfig,
    ReceivedFrame,
    TrackedSighting,
)
from mantagrid.mocap.natnet.protocol import RigidBodyPose, Version
from mantagrid.platform.base import FloatArray, TrackedPose

Matrix3 = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]

Y_UP_TO_Z_UP: Matrix3 = ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))
"""Motive (Y up) to platform (Z up): x_p = x_m, y_p = -z_m, z_p = y_m (det +1)."""

_ORTHONORMAL_TOLERANCE = 1e-6


class MocapCalibration(ConfigModel):
    """The transform from the mocap frame to the platform frame."""

    rotation: Matrix3 = Field(Y_UP_TO_Z_UP, description="3x3 proper rotation C, row-major")
    scale: float = Field(1.0, gt=0.0, le=1000.0, description="e.g. 0.001 if Motive sends mm")
    translation_m: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="platform position of the mocap origin"
    )

    @field_validator("rotation")
    @classmethod
    def _proper_rotation(cls, rotation: Matrix3) -> Matrix3:
        matrix = np.array(rotation, dtype=float)
        if not np.all(np.isfinite(matrix)):
            raise ValueError("the calibration rotation must be finite")
        if not np.allclose(matrix @ matrix.T, np.eye(3), atol=_ORTHONORMAL_TOLERANCE):
            raise ValueError("the calibration rotation must be orthonormal (C @ C.T == I)")
        determinant = float(np.linalg.det(matrix))
        if determinant < 0.0:
            raise ValueError(
                f"the calibration rotation has determinant {determinant:+.3f}: it is a "
                "reflection (it would turn a right-handed frame left-handed); use a rotation"
            )
        return rotation

    @field_validator("translation_m")
    @classmethod
    def _finite(cls, value: tuple[float, float, float]) -> tuple[float, float, float]:
        if not all(math.isfinite(v) for v in value):
            raise ValueError("the calibration translation must be finite")
        return value

    def matrix(self) -> FloatArray:
        """``C`` as a 3x3 array."""
        return np.array(self.rotation, dtype=float)

    def position(self, mocap_xyz: Any) -> FloatArray:
        """A mocap position in the platform frame (metres)."""
        rotated: FloatArray = self.matrix() @ np.asarray(mocap_xyz, dtype=float)
        out: FloatArray = self.scale * rotated + np.asarray(self.translation_m, dtype=float)
        return out

    def quaternion(self, mocap_xyzw: Any) -> FloatArray:
        """A mocap (qx, qy, qz, qw) as a unit platform (w, x, y, z); identity if degenerate."""
        q = np.asarray(mocap_xyzw, dtype=float)
        vector = self.matrix() @ q[:3]
        out = np.array([q[3], vector[0], vector[1], vector[2]])
        norm = float(np.linalg.norm(out))
        if not (math.isfinite(norm) and norm > 1e-12):
            return np.array([1.0, 0.0, 0.0, 0.0])
        return np.asarray(out / norm, dtype=np.float64)


def _ipv4(value: str) -> str:
    try:
        socket.inet_aton(value)
    except OSError:
        raise ValueError(f"{value!r} is not an IPv4 address") from None
    return value


class MocapConfig(ConfigModel):
    """Where Motive is, which rigid body is which object, and the calibration."""

    server_address: str = Field("127.0.0.1", description="the Motive PC")
    local_address: str = Field(
        "127.0.0.1", description="this PC's interface (joins the multicast group on it)"
    )
    command_port: int = Field(1510, ge=1, le=65535)
    data_port: int = Field(1511, ge=1, le=65535)
    multicast_group: str | None = Field(
        None, description="e.g. 239.255.42.99 (Motive's default); None: unicast"
    )
    natnet_version: str | None = Field(None, description="e.g. '3.1'; None: from the server")
    objects: dict[str, int | str] = Field(
        min_length=1, description="object name -> rigid body id (int) or Motive name (str)"
    )
    calibration: MocapCalibration = MocapCalibration()
    staleness_limit_s: float = Field(0.05, gt=0.0, le=10.0)
    connect_timeout_s: float = Field(2.0, gt=0.0, le=60.0)
    first_frame_timeout_s: float = Field(2.0, gt=0.0, le=60.0)

    @field_validator("server_address", "local_address")
    @classmethod
    def _address(cls, value: str) -> str:
        return _ipv4(value)

    @field_validator("multicast_group")
    @classmethod
    def _group(cls, value: str | None) -> str | None:
        if value is None:
            return None
        if not 224 <= socket.inet_aton(_ipv4(value))[0] <= 239:
            raise ValueError(f"{value!r} is not an IPv4 multicast group (224.0.0.0/4)")
        return value

    @field_validator("natnet_version")
    @classmethod
    def _version(cls, value: str | None) -> str | None:
        if value is not None:
            try:
                Version.parse(value)
            except ConfigError as exc:
                raise ValueError(str(exc)) from None
        return value

    @model_validator(mode="after")
    def _unique_ids(self) -> MocapConfig:
        ids = [v for v in self.objects.values() if isinstance(v, int)]
        repeated = sorted({i for i in ids if ids.count(i) > 1})
        if repeated:
            raise ValueError(f"rigid body ids used by two objects: {repeated}")
        return self

    def version(self) -> Version | None:
        return None if self.natnet_version is None else Version.parse(self.natnet_version)

    def client_config(self) -> NatNetClientConfig:
        """The NatNet client settings this configuration implies."""
        return NatNetClientConfig(
            server_address=self.server_address,
            local_address=self.local_address,
            command_port=self.command_port,
            data_port=self.data_port,
            multicast_group=self.multicast_group,
            version=self.version(),
            connect_timeout_s=self.connect_timeout_s,
        )


def load_mocap_config(data: Mapping[str, Any]) -> MocapConfig:
    """Validate a mapping (a parsed YAML block); :class:`HardwareConfigError` if it is bad."""
    try:
        return MocapConfig.model_validate(dict(data))
    except ValidationError as exc:
        problems = "; ".join(
            f"{'.'.join(str(p) for p in err['loc']) or 'mocap'}: {err['msg']}"
            for err in exc.errors()
        )
        raise HardwareConfigError(f"bad mocap configuration: {problems}") from None


class MocapTracker:
    """Tracked object poses from a NatNet server, in the platform frame."""

    def __init__(
        self,
        config: MocapConfig,
        *,
        clock: Callable[[], float] = time.monotonic,
        client: NatNetClient | None = None,
    ) -> None:
        self.config = config
        self._clock = clock
        self._client = client or NatNetClient(config.client_config(), clock=clock)
        self._ids: dict[str, int] = {}
        self._started = False
        self._closed = False

    @property
    def client(self) -> NatNetClient:
        return self._client

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.config.objects)

    @property
    def rigid_body_ids(self) -> dict[str, int]:
        """Object name -> rigid body id (names resolved through the model definitions)."""
        return dict(self._ids)

    def start(self) -> None:
        """Connect, resolve names, wait for the first frame; :class:`MocapError` on timeout.

        A failure of the NatNet library (no server, no frame in time) is raised as a
        :class:`MocapError` with the same message, the :class:`NatNetError` as its cause.
        """
        if self._closed:
            raise MocapError("the mocap tracker is closed")
        if self._started:
            return
        try:
            self._start()
        except NatNetError as exc:
            raise MocapError(str(exc)) from exc
        self._started = True

    def _start(self) -> None:
        client = self._client
        client.connect(self.config.connect_timeout_s)
        by_name = {k: v for k, v in self.config.objects.items() if isinstance(v, str)}
        ids = {k: v for k, v in self.config.objects.items() if isinstance(v, int)}
        if by_name:
            names = {d.name: d.id for d in client.request_model_definitions().rigid_bodies}
            missing = sorted(v for v in by_name.values() if v not in names)
            if missing:
                raise HardwareConfigError(
                    f"rigid bodies {missing} are not in Motive's model definitions "
                    f"(it has: {', '.join(sorted(names)) or 'none'})"
                )
            ids.update({k: names[v] for k, v in by_name.items()})
        repeated = sorted({i for i in ids.values() if list(ids.values()).count(i) > 1})
        if repeated:
            raise HardwareConfigError(f"rigid body ids used by two objects: {repeated}")
        self._ids = {name: ids[name] for name in self.config.objects}
        client.wait_for_frame(self.config.first_frame_timeout_s)

    def poses(self, now: float | None = None) -> dict[str, TrackedPose]:
        """One pose per object at time ``now`` (the tracker's clock; default: now)."""
        if not self._started:
            self.start()
        latest = self._client.latest_frame()
        if latest is None:  # pragma: no cover - start() waited for a frame
            raise MocapError("no NatNet frame has arrived")
        at = self._clock() if now is None else now
        fresh = at - latest.received_at_s <= self.config.staleness_limit_s
        in_frame = {body.id: body for body in latest.frame.rigid_bodies}
        tracked = self._client.last_tracked()
        return {
            name: self._pose(name, rid, latest, in_frame.get(rid), tracked.get(rid), fresh)
            for name, rid in self._ids.items()
        }

    def _pose(
        self,
        name: str,
        rigid_body_id: int,
        latest: ReceivedFrame,
        body: RigidBodyPose | None,
        sighting: TrackedSighting | None,
        fresh: bool,
    ) -> TrackedPose:
        cal = self.config.calibration
        if body is not None and body.valid and fresh and _finite(body):
            return TrackedPose(
                name,
                cal.position(body.position),
                cal.quaternion(body.quaternion_xyzw),
                True,
                latest.received_at_s,
            )
        if sighting is not None and _finite(sighting.pose):
            return TrackedPose(
                name,
                cal.position(sighting.pose.position),
                cal.quaternion(sighting.pose.quaternion_xyzw),
                False,
                sighting.received_at_s,
            )
        return TrackedPose(name, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), False, 0.0)

    def describe(self) -> dict[str, Any]:
        """Settings for a run folder's resolved config."""
        return {
            "tracker": type(self).__name__,
            **self.config.model_dump(mode="json"),
            "rigid_body_ids": self.rigid_body_ids,
            "natnet_version": str(self._client.version) if self._client.version else None,
        }

    def close(self) -> None:
        """Stop the client (idempotent)."""
        self._closed = True
        self._client.close()

    def __enter__(self) -> MocapTracker:
        try:
            self.start()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


def _finite(body: RigidBodyPose) -> bool:
    return all(math.isfinite(v) for v in (*body.position, *body.quaternion_xyzw))
