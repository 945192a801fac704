"""OptiTrack NatNet over UDP: wire format, capture files, a client and a server emulator.

- :mod:`.protocol`: message ids, typed messages, :func:`~.protocol.decode_packet` and the
  encoders (NatNet 2.x, 3.x and 4.x); the pieces are :mod:`.messages` (the dataclasses),
  :mod:`.wire` (the header and a bounds-checked reader), :mod:`.decode` and :mod:`.encode`;
- :mod:`.pcap`: UDP payloads out of pcap / pcapng captures;
- :mod:`.client`: a NatNet client (command socket, unicast or multicast data, a receiver
  thread keeping the latest frame);
- :mod:`.server`: a NatNet server emulator that answers like Motive and streams frames
  (``mantagrid mocap serve``, and the emulated-hardware tests).

Import rules: the standard library and :mod:`mantagrid.errors` only (no numpy, no other
part of mantagrid), so it could be lifted out as a package of its own. Its errors are its
own: :class:`~mantagrid.errors.NatNetError` and its children (decode, encode, capture file,
link), none of them a hardware error; the tracker (:mod:`mantagrid.mocap.tracker`) turns a
failure of the link into the platform's :class:`~mantagrid.errors.MocapError`. Nothing
here opens a socket or starts a thread at import.
"""
