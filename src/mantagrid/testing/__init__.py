"""Test harnesses: what emulated end-to-end runs put in place of the physical world.

- :mod:`.firmware`: builds the board firmware for the host (the emulator and the C++ unit
  tests, from the sources shipped in ``mantagrid/firmware``) and runs emulator processes
  (:class:`~.firmware.EmulatedBoard`); ``python -m mantagrid.testing.firmware`` for humans;
- :mod:`.kinematic`: :class:`~.kinematic.KinematicWorld`, objects sliding on a surface
  that follows the heights the emulated boards measured, streamed as mocap frames through
  the NatNet server emulator;
- :mod:`.rig`: the emulated rig (nine boards, the NatNet server emulator, the world, a
  platform YAML; :func:`~.rig.open_rig`) and its fault injection (damaged frames, a board
  unplugged and plugged back at the same URL, mocap dropouts);
- :mod:`.soak_plan` and :mod:`.soak`: a soak, many reach tasks on the rig with faults
  injected, run by a supervisor process around a worker (``benchmarks/soak.py``).

The NatNet server emulator itself is a product feature (``mantagrid mocap serve``) and
lives in :mod:`mantagrid.mocap.natnet.server`.

Import rules: a harness may import anything in mantagrid (the mock platform, the mocap
package, the drivers' types) and the standard library; it is shipped so that users can
test their own rigs and code the same way. Nothing in mantagrid outside this package
imports it: not the platform, the drivers, mocap or the CLI (the tests and the benchmarks
do). Nothing here builds, starts or opens anything at import.
"""
