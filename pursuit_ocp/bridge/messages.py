"""Wire format of the UDP robot bridge: the header, the messages, their payloads and the MAC.

Pure code: no sockets, no clocks and no state. :mod:`pursuit_ocp.bridge.protocol`
builds the two ends of the link (sessions, replay windows) on it.

Every datagram (network byte order)::

    offset  size  field
         0     4  magic b"POCP"
         4     1  protocol version (1)
         5     1  message type (MsgType)
         6     4  session id, u32 (0 during the handshake)
        10     8  sequence number, u64, per direction, strictly increasing
        18     8  send time, f64: the sender's monotonic clock, s
        26     2  payload length n, u16
        28     n  payload (per message type, below)
      28+n    32  HMAC-SHA256 of bytes [0, 28+n) under the direction's key

Keys: from the 32-byte pre-shared key ``psk`` each direction has its own key,
``K_c2r = HMAC(psk, "client->robot")`` and ``K_r2c = HMAC(psk, "robot->client")``
(a datagram reflected back at its sender fails the MAC). The handshake
(HELLO, HELLO_ACK) is authenticated with those; everything after it with
session keys bound to both fresh nonces and the session id,
``HMAC(K_dir, "session" | client_nonce | server_nonce | session_id)``, so a
datagram of an old session is useless in a new one. The key derivations and the
key file are :mod:`pursuit_ocp.bridge.keys` (re-exported here).

Messages and payloads:

===========  ==========  ===============================================================
HELLO        c -> r      client nonce (16 B), client wall time (f64, Unix s)
HELLO_ACK    r -> c      echo of the client nonce (16 B), server nonce (16 B); the header
                         carries the new session id
PLAN         c -> r      plan id u32, speed cap f32 (m/s), t_base f64 (the client's mission
                         time at sending, s), n u16, then n samples of (dt f32 = t - t_base
                         s, x f64 m, y f64 m, theta f32 rad, v f32 m/s), dt increasing
FEEDBACK     r -> c      t f64 (mission time of the sample, -1 before any plan), x, y, theta
                         f64, v, omega, along- and cross-track error f32, echo of the send
                         time of the last accepted client datagram f64 and how long the
                         robot held it f32, plan id u32, mode u8, datagrams accepted in
                         this session u32, the robot's reject counters (10 x u32, REASONS)
STOP         c -> r      empty
===========  ==========  ===============================================================
"""

from __future__ import annotations

import hashlib
import hmac
import struct
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple, Optional, Union

import numpy as np

from .keys import KEY_HINT, KEY_SIZE, direction_keys, load_key, session_keys

__all__ = [
    "MAGIC",
    "VERSION",
    "KEY_SIZE",
    "NONCE_SIZE",
    "MAC_SIZE",
    "HEADER",
    "REASONS",
    "MAX_SAMPLES",
    "DEFAULT_MAX_AGE",
    "HELLO_MAX_SKEW",
    "KEY_HINT",
    "MsgType",
    "Mode",
    "Hello",
    "HelloAck",
    "Plan",
    "Feedback",
    "Stop",
    "Message",
    "Received",
    "encode",
    "decode",
    "finite",
    "length_fits",
    "mac",
    "seal_datagram",
    "load_key",
    "direction_keys",
    "session_keys",
]

MAGIC = b"POCP"
VERSION = 1
NONCE_SIZE = 16
MAC_SIZE = 32
#: magic, version, type, session, seq, send time, payload length (28 bytes).
HEADER = struct.Struct("!4sBBIQdH")
#: Why a datagram was dropped; also the order of the counters in FEEDBACK.
REASONS = (
    "short",
    "magic",
    "version",
    "type",
    "length",
    "session",
    "mac",
    "payload",
    "replay",
    "stale",
)
#: Most samples one PLAN carries (keeps a datagram under a 1500-byte MTU).
MAX_SAMPLES = 48
#: Default bound on how much later than the best datagram so far one may arrive, s.
DEFAULT_MAX_AGE = 0.5
#: Largest accepted difference between a HELLO's wall time and the robot's, s.
HELLO_MAX_SKEW = 30.0

_LIMIT = 1e6  # |x|, |y| bound, m
_U32 = 0xFFFFFFFF


class MsgType(IntEnum):
    """The message type byte."""

    HELLO = 1
    HELLO_ACK = 2
    PLAN = 3
    FEEDBACK = 4
    STOP = 5


class Mode(IntEnum):
    """What the robot is doing (FEEDBACK ``mode``)."""

    IDLE = 0  # no plan received yet
    TRACKING = 1  # following a plan
    STOPPING = 2  # controlled ramp to rest (watchdog, plan ran out, STOP)
    STOPPED = 3  # at rest, waiting for a fresh plan


@dataclass(frozen=True)
class Hello:
    """Handshake request: ``client_nonce`` (16 bytes), ``wall_time`` (Unix s)."""

    client_nonce: bytes
    wall_time: float


@dataclass(frozen=True)
class HelloAck:
    """Handshake answer: the echoed ``client_nonce`` and a fresh ``server_nonce``."""

    client_nonce: bytes
    server_nonce: bytes


@dataclass(frozen=True, eq=False)
class Plan:
    """A piece of the reference to track.

    Attributes
    ----------
    plan_id : int
        Which plan this is a piece of (u32; resends keep it).
    v_cap : float
        Speed limit while tracking it, m/s (the plan's velocity barrier).
    t_base : float
        The client's mission time when the datagram was sent, s.
    samples : ndarray, shape (n, 5)
        ``t`` (mission time, s), ``x``, ``y`` (m), ``theta`` (rad), ``v`` (m/s);
        1 <= n <= MAX_SAMPLES, ``t`` strictly increasing.
    """

    plan_id: int
    v_cap: float
    t_base: float
    samples: np.ndarray


@dataclass(frozen=True)
class Feedback:
    """The robot's state report (units: s, m, rad, m/s, rad/s); see the module table."""

    t: float
    x: float
    y: float
    theta: float
    v: float
    omega: float
    e_along: float
    e_lat: float
    echo_time: float
    echo_delay: float
    plan_id: int
    mode: int
    n_received: int
    rejects: tuple[int, ...]


@dataclass(frozen=True)
class Stop:
    """Ramp to a controlled stop and forget the plan."""


Message = Union[Hello, HelloAck, Plan, Feedback, Stop]


class Received(NamedTuple):
    """An accepted datagram: its header fields and decoded message."""

    type: MsgType
    session: int
    seq: int
    send_time: float
    message: Message


# ------------------------------------------------------------------ payload codecs

_HELLO = struct.Struct("!16sd")
_ACK = struct.Struct("!16s16s")
_PLAN_HEAD = struct.Struct("!IfdH")
_SAMPLE = np.dtype([("dt", ">f4"), ("x", ">f8"), ("y", ">f8"), ("theta", ">f4"), ("v", ">f4")])
_FEEDBACK = struct.Struct("!ddddffffdfIBI" + "I" * len(REASONS))
_MODES = frozenset(int(m) for m in Mode)
_FIXED = {
    MsgType.HELLO: _HELLO.size,
    MsgType.HELLO_ACK: _ACK.size,
    MsgType.FEEDBACK: _FEEDBACK.size,
    MsgType.STOP: 0,
}


def encode(msg: Message) -> tuple[MsgType, bytes]:
    """Encode a message as its type and payload.

    Parameters
    ----------
    msg : Hello, HelloAck, Plan, Feedback or Stop

    Returns
    -------
    (MsgType, bytes)

    Raises
    ------
    ValueError
        Our own data out of range (e.g. a plan the robot would reject).
    """
    if isinstance(msg, Hello):
        return MsgType.HELLO, _HELLO.pack(msg.client_nonce, msg.wall_time)
    if isinstance(msg, HelloAck):
        return MsgType.HELLO_ACK, _ACK.pack(msg.client_nonce, msg.server_nonce)
    if isinstance(msg, Plan):
        s = np.asarray(msg.samples, dtype=float).reshape(-1, 5)
        if not 1 <= len(s) <= MAX_SAMPLES or not np.all(np.isfinite(s)):
            raise ValueError(f"a plan needs 1..{MAX_SAMPLES} finite samples, got {len(s)}")
        rec = np.empty(len(s), dtype=_SAMPLE)
        rec["dt"], rec["x"], rec["y"] = s[:, 0] - msg.t_base, s[:, 1], s[:, 2]
        rec["theta"], rec["v"] = s[:, 3], s[:, 4]
        head = _PLAN_HEAD.pack(msg.plan_id & _U32, min(float(msg.v_cap), 1e6), msg.t_base, len(s))
        if decode(MsgType.PLAN, head + rec.tobytes()) is None:  # what the robot checks
            raise ValueError(
                "plan out of range: needs increasing times (float32 steps), "
                "v >= 0, v_cap >= 0, |x|, |y| < 1e6"
            )
        return MsgType.PLAN, head + rec.tobytes()
    if isinstance(msg, Feedback):
        rej = [min(int(c), _U32) for c in msg.rejects]
        return MsgType.FEEDBACK, _FEEDBACK.pack(
            msg.t,
            msg.x,
            msg.y,
            msg.theta,
            msg.v,
            msg.omega,
            msg.e_along,
            msg.e_lat,
            msg.echo_time,
            msg.echo_delay,
            msg.plan_id & _U32,
            int(msg.mode),
            min(int(msg.n_received), _U32),
            *rej,
        )
    if isinstance(msg, Stop):
        return MsgType.STOP, b""
    raise ValueError(f"not a protocol message: {msg!r}")


def finite(*values) -> bool:
    """True when every value is a finite number."""
    return bool(np.all(np.isfinite(np.asarray(values, dtype=float))))


def decode(mtype: MsgType, payload: bytes) -> Optional[Message]:
    """Decode a payload whose size passed :func:`length_fits`; None if a field is invalid."""
    if mtype == MsgType.HELLO:
        nonce, wall = _HELLO.unpack(payload)
        return Hello(nonce, wall) if finite(wall) else None
    if mtype == MsgType.HELLO_ACK:
        return HelloAck(*_ACK.unpack(payload))
    if mtype == MsgType.PLAN:
        plan_id, v_cap, t_base, n = _PLAN_HEAD.unpack_from(payload)
        if not 1 <= n <= MAX_SAMPLES or len(payload) != _PLAN_HEAD.size + n * _SAMPLE.itemsize:
            return None
        rec = np.frombuffer(payload, dtype=_SAMPLE, offset=_PLAN_HEAD.size)
        s = np.column_stack(
            [rec["dt"].astype(float) + t_base, rec["x"], rec["y"], rec["theta"], rec["v"]]
        )
        if not (
            finite(v_cap, t_base)
            and np.all(np.isfinite(s))
            and v_cap >= 0
            and abs(t_base) < 1e9
            and np.all(np.diff(rec["dt"]) > 0)
            and np.all(np.abs(s[:, 1:3]) < _LIMIT)
            and np.all(s[:, 4] >= 0)
        ):
            return None
        return Plan(plan_id, float(v_cap), float(t_base), s)
    if mtype == MsgType.FEEDBACK:
        f = _FEEDBACK.unpack(payload)
        if not finite(*f[:10]) or f[11] not in _MODES:
            return None
        # f is tuple[Any, ...]: mypy cannot see that *f[:13] stops short of `rejects`
        return Feedback(*f[:13], rejects=tuple(f[13:]))  # type: ignore[misc]
    return Stop()


def length_fits(mtype: MsgType, length: int) -> bool:
    """Whether a payload of ``length`` bytes can be one of type ``mtype`` (fixed sizes; a
    PLAN at least its head)."""
    return _FIXED.get(mtype, length) == length and not (
        mtype == MsgType.PLAN and length < _PLAN_HEAD.size
    )


# ------------------------------------------------------------------ datagrams


def mac(key: bytes, body: bytes) -> bytes:
    """HMAC-SHA256 of ``body`` (header and payload) under ``key``, 32 bytes."""
    return hmac.new(key, body, hashlib.sha256).digest()


def seal_datagram(
    key: bytes, mtype: MsgType, session: int, seq: int, send_time: float, payload: bytes
) -> bytes:
    """A whole datagram: header, ``payload`` and its MAC under ``key``.

    Parameters
    ----------
    key : bytes
        The direction's (or session's) 32-byte key.
    mtype : MsgType
    session : int
        Session id, u32 (0 during the handshake).
    seq : int
        Sequence number, u64.
    send_time : float
        The sender's monotonic clock, s.
    payload : bytes
        As made by :func:`encode` (or anything, to test a receiver).

    Returns
    -------
    bytes
    """
    body = HEADER.pack(MAGIC, VERSION, mtype, session, seq, float(send_time), len(payload))
    body += payload
    return body + mac(key, body)
