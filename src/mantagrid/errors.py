"""The one exception tree of mantagrid.

Every error raised on purpose by the package is a :class:`MantagridError`; its message says
what was wrong and what is allowed, so the command line can print it as one line.
"""

from __future__ import annotations


class MantagridError(Exception):
    """Base class of every error mantagrid raises on purpose."""


class ConfigError(MantagridError, ValueError):
    """A configuration value or a command-line argument is malformed or out of range."""


class GridSpecError(ConfigError):
    """A grid description (for instance ``--grid 2x2``) is malformed or out of range."""


class LayoutError(MantagridError, ValueError):
    """A layout query named a module or actuator that does not exist, or an invalid pair."""


class PointOutsideError(LayoutError):
    """A point lies outside the platform's workspace."""


class UnknownObjectError(ConfigError):
    """An object name is not in the catalogue."""


class ObjectSpecError(ConfigError):
    """A custom object specification is malformed."""


class MissingExtraError(MantagridError, ImportError):
    """An optional dependency is not installed; the message names the install command."""


class PlatformError(MantagridError):
    """A backend could not do what was asked (bad scene, used after close, ...)."""


class SceneError(PlatformError, ValueError):
    """A scene cannot be set up: object outside the platform, overlapping objects, ..."""


class SimulationError(PlatformError):
    """The simulation reached a state it cannot continue from (non-finite values)."""


class RunFolderError(MantagridError):
    """A run folder cannot be written or read."""


class PlanningError(MantagridError):
    """The multi-object planner cannot produce a plan (see the subclasses)."""


class PlanRequestError(PlanningError, ConfigError):
    """A planning request is ill-posed: a target outside the grid, two targets in one module."""


class InfeasiblePlanError(PlanningError):
    """No conflict-free plan exists (or none was found within the search limits)."""


class RouteBlockedError(PlanningError):
    """No module route avoids the dead actuators (the message names them)."""


class ControlError(MantagridError):
    """A controller was configured or used wrongly (bad gains, a point outside its module)."""


class HardwareError(PlatformError):
    """Something went wrong talking to the real platform (boards, serial, mocap)."""


class SerialProtocolError(HardwareError):
    """A serial frame is malformed: bad checksum, unknown command, truncated, out of sequence."""


class BoardError(HardwareError):
    """An actuator board misbehaves: wrong identity, reported fault, refused command."""


class BoardDisconnectedError(BoardError):
    """An actuator board stopped answering or its port disappeared."""


class StalledActuatorError(BoardError):
    """An actuator's encoder does not follow its command (``actuators``: which)."""

    def __init__(self, message: str, actuators: tuple[int, ...] = ()) -> None:
        super().__init__(message)
        self.actuators = actuators


class HardwareConfigError(ConfigError):
    """A hardware YAML (boards, calibration, mocap ids) is malformed or inconsistent."""


class MocapError(HardwareError):
    """The platform's motion capture failed: no server, no frame in time, a lost rigid body.

    Raised by the tracker (:mod:`mantagrid.mocap.tracker`); when the NatNet library is the
    cause, the :class:`NatNetError` is chained as ``__cause__`` and gives the message.
    """


class NatNetError(MantagridError):
    """The NatNet library (:mod:`mantagrid.mocap.natnet`) failed; the base of its errors.

    Not a :class:`HardwareError`: the library decodes files and serves emulated frames too.
    """


class NatNetDecodeError(NatNetError, ValueError):
    """A NatNet packet is malformed or truncated, or of an unsupported version."""


class NatNetLinkError(NatNetError):
    """A NatNet socket failed or a wait ran out: no server answered, no frame in time, a
    client or server used after close or started twice."""


class ExperimentError(MantagridError):
    """An experiment name or option is unknown, or an experiment could not complete."""


class ClusterError(ExperimentError):
    """The Ray cluster given for trials (``--executor ray --address``) cannot be used."""


class NatNetEncodeError(NatNetError, ValueError):
    """A NatNet message cannot be encoded: a value out of range, a packet over 64 KiB."""


class CaptureFileError(NatNetError, ValueError):
    """A pcap/pcapng capture file is malformed, truncated or of an unsupported link type."""


class FrameChecksumError(SerialProtocolError):
    """A serial frame's checksum does not match its bytes (damaged on the line)."""


class BoardRefusedError(BoardError):
    """A board answered a command with an error reply; ``code`` is the reply's error code."""

    def __init__(self, message: str, code: str = "", axis: int | None = None) -> None:
        super().__init__(message)
        self.code = code
        self.axis = axis


class EncoderFaultError(BoardError):
    """An actuator's encoder stopped answering or lost its magnet."""


def require_extra(module: str, extra: str) -> None:
    """Raise :class:`MissingExtraError` naming the install command if ``module`` is missing."""
    import importlib.util

    if importlib.util.find_spec(module) is None:
        raise MissingExtraError(
            f"the '{module}' package is needed here but is not installed; "
            f"install it with: pip install 'mantagrid[{extra}]'"
        )


class PlatformContractError(MantagridError, AssertionError):
    """A backend breaks the Platform contract (raised by ``mantagrid.platform.checks``)."""
