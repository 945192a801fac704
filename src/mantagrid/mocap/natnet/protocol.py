"""The NatNet protocol in one import: message ids, typed messages, decoder and encoders.

Every UDP payload is ``uint16 message id, uint16 body length, body`` (little-endian).
:func:`decode_packet` turns one into its typed message (:class:`FrameOfData`,
:class:`ServerInfo`, :class:`ModelDefinitions`, ...) for NatNet bitstream 2.0 to 4.x and
raises :class:`~mantagrid.errors.NatNetDecodeError` on anything malformed;
:func:`encode_packet` (or ``ENCODERS[type(message)]``) builds packets back, exactly.

The pieces live in :mod:`.messages` (the dataclasses), :mod:`.decode` and :mod:`.encode`.
"""

from __future__ import annotations

from mantagrid.mocap.natnet import messages as _messages
from mantagrid.mocap.natnet.decode import decode_packet, peek_message_id
from mantagrid.mocap.natnet.encode import ENCODERS, MAX_BODY, encode_packet
from mantagrid.mocap.natnet.messages import *  # noqa: F403  (every name of messages.__all__)
from mantagrid.mocap.natnet.messages import MessageId

NAT_CONNECT = MessageId.CONNECT
NAT_SERVERINFO = MessageId.SERVERINFO
NAT_REQUEST = MessageId.REQUEST
NAT_RESPONSE = MessageId.RESPONSE
NAT_REQUEST_MODELDEF = MessageId.REQUEST_MODELDEF
NAT_MODELDEF = MessageId.MODELDEF
NAT_REQUEST_FRAMEOFDATA = MessageId.REQUEST_FRAMEOFDATA
NAT_FRAMEOFDATA = MessageId.FRAMEOFDATA
NAT_MESSAGESTRING = MessageId.MESSAGESTRING
NAT_DISCONNECT = MessageId.DISCONNECT
NAT_KEEPALIVE = MessageId.KEEPALIVE
NAT_DISCONNECTBYTIMEOUT = MessageId.DISCONNECTBYTIMEOUT
NAT_ECHOREQUEST = MessageId.ECHOREQUEST
NAT_ECHORESPONSE = MessageId.ECHORESPONSE
NAT_DISCOVERY = MessageId.DISCOVERY
NAT_UNRECOGNIZED_REQUEST = MessageId.UNRECOGNIZED_REQUEST

__all__ = [
    "ENCODERS",
    "MAX_BODY",
    "NAT_CONNECT",
    "NAT_DISCONNECT",
    "NAT_DISCONNECTBYTIMEOUT",
    "NAT_DISCOVERY",
    "NAT_ECHOREQUEST",
    "NAT_ECHORESPONSE",
    "NAT_FRAMEOFDATA",
    "NAT_KEEPALIVE",
    "NAT_MESSAGESTRING",
    "NAT_MODELDEF",
    "NAT_REQUEST",
    "NAT_REQUEST_FRAMEOFDATA",
    "NAT_REQUEST_MODELDEF",
    "NAT_RESPONSE",
    "NAT_SERVERINFO",
    "NAT_UNRECOGNIZED_REQUEST",
    "decode_packet",
    "encode_packet",
    "peek_message_id",
]
__all__ += _messages.__all__  # the message types, ids and versions
