"""Motion capture: the NatNet library, and the tracker that adapts it to the platform.

- :mod:`mantagrid.mocap.natnet`: OptiTrack NatNet over UDP (codec, pcap reader, client,
  Motive emulator server), a library of its own;
- :mod:`mantagrid.mocap.tracker`: :class:`~mantagrid.mocap.tracker.MocapTracker`,
  :class:`~mantagrid.mocap.tracker.MocapConfig` and
  :class:`~mantagrid.mocap.tracker.MocapCalibration`: the rigid bodies a NatNet client
  receives, as the platform's :class:`~mantagrid.platform.base.TrackedPose` in the
  platform frame.

Import rules: ``mocap.natnet`` imports the standard library and :mod:`mantagrid.errors`
only. ``mocap.tracker`` imports ``mocap.natnet``, numpy, pydantic and
:mod:`mantagrid.platform.base` (the pose type of the Platform contract). Nothing here
imports the board drivers, a backend, MuJoCo or :mod:`mantagrid.testing`; the hardware
platform (:mod:`mantagrid.platform.hardware`) imports this package, never the reverse.
Nothing opens a socket or starts a thread at import.
"""
