"""A stand-in for the physical world in emulated hardware runs.

On the real rig the fabric moves because the actuators move, objects slide on it, and the
motion capture sees them. In an emulated run the actuators are emulated boards and the
motion capture is a :class:`~mantagrid.mocap.natnet.server.NatNetServer`; what
is missing is the fabric and the objects. :class:`KinematicWorld` supplies them:

- it runs a :class:`~mantagrid.platform.mock.MockPlatform` (point masses sliding downhill on
  the bilinear surface through the actuator heights; see its documentation) in a thread at
  ``step_s`` of wall-clock time per step;
- the mock's actuators follow the heights the emulated boards *measured* (fed with
  :meth:`KinematicWorld.set_heights`, for instance from a bus that reports every read), so
  the objects respond to what the firmware did, not to what was commanded;
- after every step it pushes the objects' true poses, turned into the mocap frame with the
  inverse of the mocap calibration, into a
  :class:`~mantagrid.mocap.natnet.pose_sources.PushedPoses` the server streams from.

:meth:`KinematicWorld.hide` takes an object out of the stream (an occluded rigid body).
Nothing starts at construction; :meth:`start` / :meth:`stop` (or the context manager) run
and join the thread.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Mapping
from types import TracebackType

import numpy as np

from mantagrid.errors import PlatformError
from mantagrid.layout import Layout
from mantagrid.mocap.natnet.pose_sources import PushedPoses
from mantagrid.mocap.natnet.protocol import RigidBodyPose
from mantagrid.mocap.tracker import MocapCalibration
from mantagrid.platform.base import ActuatorLimits, FloatArray, Scene
from mantagrid.platform.mock import MockConfig, MockPlatform

_MAX_CATCH_UP_STEPS = 5


def to_mocap_position(calibration: MocapCalibration, position: FloatArray) -> FloatArray:
    """The mocap-frame position that the calibration maps to ``position`` (platform frame)."""
    shifted = np.asarray(position, dtype=float) - np.asarray(calibration.translation_m)
    out: FloatArray = calibration.matrix().T @ shifted / calibration.scale
    return out


def to_mocap_quaternion(
    calibration: MocapCalibration, quaternion_wxyz: FloatArray
) -> tuple[float, float, float, float]:
    """The mocap (qx, qy, qz, qw) that the calibration maps to a platform (w, x, y, z)."""
    q = np.asarray(quaternion_wxyz, dtype=float)
    vector = calibration.matrix().T @ q[1:]
    return (float(vector[0]), float(vector[1]), float(vector[2]), float(q[0]))


class KinematicWorld:
    """Objects on a fabric that follows measured heights, streamed as mocap frames."""

    def __init__(
        self,
        layout: Layout,
        poses: PushedPoses,
        rigid_bodies: Mapping[str, int],
        calibration: MocapCalibration | None = None,
        *,
        config: MockConfig | None = None,
        limits: ActuatorLimits | None = None,
        step_s: float = 0.01,
    ) -> None:
        if not (math.isfinite(step_s) and 0.001 <= step_s <= 0.1):
            raise PlatformError(f"world step {step_s!r} s out of range (0.001 to 0.1 s)")
        self.layout = layout
        self.poses = poses
        self.rigid_bodies = dict(rigid_bodies)
        self.calibration = calibration or MocapCalibration()
        self.step_s = step_s
        self._mock = MockPlatform(
            layout,
            (config or MockConfig()).model_copy(update={"actuator_time_constant_s": 0.0}),
            limits=limits,
            control_period_s=step_s,
        )
        self._lock = threading.Lock()
        self._heights = np.zeros(layout.n_actuators)
        self._hidden: set[str] = set()
        self._ready = False
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.steps = 0
        self.errors: list[str] = []
        """Exceptions of the world thread (it keeps running)."""

    # ------------------------------------------------------------------ inputs
    def reset(self, scene: Scene) -> None:
        """Put the scene's objects where it says (a person placing them) and stream them."""
        for name in scene.names:
            if name not in self.rigid_bodies:
                raise PlatformError(f"object {name!r} has no rigid body id in the world")
        with self._lock:
            self._heights = np.zeros(self.layout.n_actuators)
            self._mock.reset(scene)
            self._ready = True
            self._publish()

    def set_heights(self, heights: Mapping[int, float]) -> None:
        """The actuator heights the boards measured (metres relative to rest)."""
        with self._lock:
            for actuator, height in heights.items():
                self._heights[actuator] = float(height)

    def hide(self, name: str) -> None:
        """Take ``name`` out of the mocap stream (occluded) until :meth:`show`."""
        with self._lock:
            self._hidden.add(name)
            self._publish()

    def show(self, name: str) -> None:
        with self._lock:
            self._hidden.discard(name)
            self._publish()

    def true_positions(self) -> dict[str, FloatArray]:
        """Ground truth, platform frame."""
        with self._lock:
            return self._mock.true_positions()

    # ------------------------------------------------------------------ the thread
    def start(self) -> KinematicWorld:
        if self._thread is not None:
            raise PlatformError("the kinematic world is already running")
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="kinematic-world", daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None:
            thread.join(timeout_s)

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def __enter__(self) -> KinematicWorld:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.stop()
        self._mock.close()

    def _run(self) -> None:
        next_step = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            if now < next_step:
                self._stop.wait(next_step - now)
                continue
            due = min(_MAX_CATCH_UP_STEPS, 1 + int((now - next_step) / self.step_s))
            next_step += due * self.step_s
            if next_step < now - self.step_s:
                next_step = now  # far behind (descheduled): skip instead of racing
            try:
                with self._lock:
                    if not self._ready:
                        continue
                    for _ in range(due):
                        self._mock.apply(self._heights)
                        self.steps += 1
                    self._publish()
            except Exception as exc:  # keep the world alive; the test reads the errors
                self.errors.append(f"{type(exc).__name__}: {exc}")

    def _publish(self) -> None:
        """Push the objects' poses (mocap frame) to the server's pose source; lock held."""
        if not self._ready:
            return
        scene = self._mock.scene
        assert scene is not None
        positions = self._mock.true_positions()
        bodies = []
        for obj in scene.objects:
            if obj.name in self._hidden:
                continue
            quat = np.array([math.cos(obj.yaw_rad / 2), 0.0, 0.0, math.sin(obj.yaw_rad / 2)])
            position = to_mocap_position(self.calibration, positions[obj.name])
            bodies.append(
                RigidBodyPose(
                    self.rigid_bodies[obj.name],
                    (float(position[0]), float(position[1]), float(position[2])),
                    to_mocap_quaternion(self.calibration, quat),
                )
            )
        self.poses.push(bodies)
