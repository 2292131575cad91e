"""Wire protocol of the UDP robot bridge: versioned, authenticated datagrams.

Pure code: no sockets and no clocks (every time is passed in), so it can be
tested, fuzzed and reasoned about on its own. :mod:`pursuit_ocp.bridge` (the
client) and :mod:`pursuit_ocp.bridge_server` (the robot) put it on a socket.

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
datagram of an old session is useless in a new one.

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

Acceptance: a receiver checks, in order, size (``short``), ``magic``,
``version``, ``type`` (unknown or wrong direction), ``length`` (header vs
datagram vs type), ``session`` (0 for the handshake, else the current one),
``mac``, ``payload`` (field ranges, finite numbers), ``replay`` (sequence
number not above the last accepted one; a HELLO nonce seen before; a
HELLO_ACK not answering the pending HELLO) and ``stale`` (the send time
lags the sender's clock as seen on the best datagram so far by more than
``max_age``; a HELLO whose wall time is off by more than ``HELLO_MAX_SKEW``).
Nothing raises: a rejected datagram is counted in ``rejects[reason]`` and
``open`` returns None.
"""
from __future__ import annotations

import hashlib
import hmac
import os
import struct
from collections import Counter, deque
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path
from typing import NamedTuple, Optional, Union

import numpy as np

from ..errors import KeyFileError

__all__ = ["MAGIC", "VERSION", "KEY_SIZE", "NONCE_SIZE", "MAC_SIZE", "HEADER", "REASONS",
           "MAX_SAMPLES", "DEFAULT_MAX_AGE", "HELLO_MAX_SKEW", "KEY_HINT", "MsgType", "Mode",
           "Hello", "HelloAck", "Plan", "Feedback", "Stop", "Received", "ClientEndpoint",
           "RobotEndpoint", "load_key", "direction_keys", "session_keys"]

MAGIC = b"POCP"
VERSION = 1
KEY_SIZE = 32
NONCE_SIZE = 16
MAC_SIZE = 32
#: magic, version, type, session, seq, send time, payload length (28 bytes).
HEADER = struct.Struct("!4sBBIQdH")
#: Why a datagram was dropped; also the order of the counters in FEEDBACK.
REASONS = ("short", "magic", "version", "type", "length", "session", "mac", "payload",
           "replay", "stale")
#: Most samples one PLAN carries (keeps a datagram under a 1500-byte MTU).
MAX_SAMPLES = 48
#: Default bound on how much later than the best datagram so far one may arrive, s.
DEFAULT_MAX_AGE = 0.5
#: Largest accepted difference between a HELLO's wall time and the robot's, s.
HELLO_MAX_SKEW = 30.0
#: How to make a key (for error messages).
KEY_HINT = ("make a 32-byte pre-shared key with `head -c 32 /dev/urandom > robot.key` (or "
            "python -c \"import os; open('robot.key', 'wb').write(os.urandom(32))\"), give the "
            "same file to both ends with --key-file robot.key and keep it private")

_LIMIT = 1e6        # |x|, |y| bound, m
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

    IDLE = 0          # no plan received yet
    TRACKING = 1      # following a plan
    STOPPING = 2      # controlled ramp to rest (watchdog, plan ran out, STOP)
    STOPPED = 3       # at rest, waiting for a fresh plan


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
    rejects: tuple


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
_FIXED = {MsgType.HELLO: _HELLO.size, MsgType.HELLO_ACK: _ACK.size,
          MsgType.FEEDBACK: _FEEDBACK.size, MsgType.STOP: 0}


def _pack(msg: Message) -> tuple[MsgType, bytes]:
    """Encode a message (our own data: raises ValueError if it is out of range)."""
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
        head = _PLAN_HEAD.pack(msg.plan_id & _U32, min(float(msg.v_cap), 1e6), msg.t_base,
                               len(s))
        if _unpack(MsgType.PLAN, head + rec.tobytes()) is None:     # what the robot checks
            raise ValueError("plan out of range: needs increasing times (float32 steps), "
                             "v >= 0, v_cap >= 0, |x|, |y| < 1e6")
        return MsgType.PLAN, head + rec.tobytes()
    if isinstance(msg, Feedback):
        rej = [min(int(c), _U32) for c in msg.rejects]
        return MsgType.FEEDBACK, _FEEDBACK.pack(
            msg.t, msg.x, msg.y, msg.theta, msg.v, msg.omega, msg.e_along, msg.e_lat,
            msg.echo_time, msg.echo_delay, msg.plan_id & _U32, int(msg.mode),
            min(int(msg.n_received), _U32), *rej)
    if isinstance(msg, Stop):
        return MsgType.STOP, b""
    raise ValueError(f"not a protocol message: {msg!r}")


def _finite(*values) -> bool:
    return bool(np.all(np.isfinite(np.asarray(values, dtype=float))))


def _unpack(mtype: MsgType, payload: bytes) -> Optional[Message]:
    """Decode a payload whose size was already checked; None if a field is invalid."""
    if mtype == MsgType.HELLO:
        nonce, wall = _HELLO.unpack(payload)
        return Hello(nonce, wall) if _finite(wall) else None
    if mtype == MsgType.HELLO_ACK:
        return HelloAck(*_ACK.unpack(payload))
    if mtype == MsgType.PLAN:
        plan_id, v_cap, t_base, n = _PLAN_HEAD.unpack_from(payload)
        if not 1 <= n <= MAX_SAMPLES or len(payload) != _PLAN_HEAD.size + n * _SAMPLE.itemsize:
            return None
        rec = np.frombuffer(payload, dtype=_SAMPLE, offset=_PLAN_HEAD.size)
        s = np.column_stack([rec["dt"].astype(float) + t_base, rec["x"], rec["y"],
                             rec["theta"], rec["v"]])
        if not (_finite(v_cap, t_base) and np.all(np.isfinite(s)) and v_cap >= 0
                and abs(t_base) < 1e9 and np.all(np.diff(rec["dt"]) > 0)
                and np.all(np.abs(s[:, 1:3]) < _LIMIT) and np.all(s[:, 4] >= 0)):
            return None
        return Plan(plan_id, float(v_cap), float(t_base), s)
    if mtype == MsgType.FEEDBACK:
        f = _FEEDBACK.unpack(payload)
        if not _finite(*f[:10]) or f[11] not in _MODES:
            return None
        return Feedback(*f[:13], rejects=tuple(f[13:]))
    return Stop()


# ------------------------------------------------------------------ keys

def direction_keys(psk: bytes) -> tuple[bytes, bytes]:
    """``(K_c2r, K_r2c)``: the per-direction keys derived from the pre-shared key."""
    return (hmac.new(psk, b"client->robot", hashlib.sha256).digest(),
            hmac.new(psk, b"robot->client", hashlib.sha256).digest())


def session_keys(psk: bytes, client_nonce: bytes, server_nonce: bytes,
                 session: int) -> tuple[bytes, bytes]:
    """``(c2r, r2c)`` keys of one session, bound to both nonces and the session id."""
    ctx = b"session" + client_nonce + server_nonce + struct.pack("!I", session)
    return tuple(hmac.new(k, ctx, hashlib.sha256).digest() for k in direction_keys(psk))



def load_key(path) -> bytes:
    """Read a pre-shared key file.

    Parameters
    ----------
    path : str or Path or None

    Returns
    -------
    bytes
        The 32-byte key.

    Raises
    ------
    KeyFileError
        No path, an unreadable file, or not exactly 32 bytes; the message says
        how to make a key.
    """
    if path is None:
        raise KeyFileError(f"no key file given: {KEY_HINT}")
    try:
        key = Path(path).read_bytes()
    except OSError as exc:
        raise KeyFileError(f"cannot read key file {path}: {exc.strerror or exc}; "
                           f"{KEY_HINT}") from None
    if len(key) != KEY_SIZE:
        raise KeyFileError(f"key file {path} holds {len(key)} bytes, expected exactly "
                           f"{KEY_SIZE}; {KEY_HINT}")
    return key


# ------------------------------------------------------------------ endpoints

class _Endpoint:
    """What both ends share: sealing, the stateless checks, replay and staleness."""

    _accepts: frozenset = frozenset()

    def __init__(self, psk: bytes, *, max_age: float = DEFAULT_MAX_AGE):
        if not isinstance(psk, (bytes, bytearray)) or len(psk) != KEY_SIZE:
            raise ValueError(f"the pre-shared key must be {KEY_SIZE} bytes")
        self._psk = bytes(psk)
        self._base_c2r, self._base_r2c = direction_keys(self._psk)
        self.max_age = float(max_age)
        #: Dropped datagrams by reason (see REASONS).
        self.rejects: Counter = Counter()
        #: Accepted datagrams by message type name.
        self.accepted: Counter = Counter()
        self.session = 0                  # 0: no session
        self._send_key: Optional[bytes] = None
        self._recv_key: Optional[bytes] = None
        self._seq = 0                     # own direction, strictly increasing, never reset
        self._last_seq = 0                # the peer's, in the current session
        self._min_delay = float("inf")    # min (receive time - peer send time) this session
        #: Send time (peer clock) and receive time (own clock) of the last accepted datagram.
        self.peer_send_time = 0.0
        self.peer_recv_time = 0.0
        #: Datagrams accepted in the current session.
        self.session_received = 0

    def _seal(self, msg: Message, now: float, key: bytes, session: int) -> bytes:
        mtype, payload = _pack(msg)
        self._seq += 1
        body = HEADER.pack(MAGIC, VERSION, mtype, session, self._seq, float(now), len(payload))
        body += payload
        return body + hmac.new(key, body, hashlib.sha256).digest()

    def _drop(self, reason: str) -> None:
        self.rejects[reason] += 1
        return None

    def _parse(self, data, key_for) -> Union[str, tuple]:
        """Stateless checks; a reason, or ``(type, session, seq, send_time, message)``."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            return "short"
        data = bytes(data)
        if len(data) < HEADER.size + MAC_SIZE:
            return "short"
        magic, version, mtype, session, seq, send_time, length = HEADER.unpack_from(data)
        if magic != MAGIC:
            return "magic"
        if version != VERSION:
            return "version"
        if mtype not in self._accepts:
            return "type"
        mtype = MsgType(mtype)
        if length != len(data) - HEADER.size - MAC_SIZE or \
                _FIXED.get(mtype, length) != length or \
                (mtype == MsgType.PLAN and length < _PLAN_HEAD.size):
            return "length"
        key = key_for(mtype, session)
        if key is None:
            return "session"
        body, mac = data[:-MAC_SIZE], data[-MAC_SIZE:]
        if not hmac.compare_digest(mac, hmac.new(key, body, hashlib.sha256).digest()):
            return "mac"
        msg = _unpack(mtype, body[HEADER.size:]) if _finite(send_time) else None
        if msg is None:
            return "payload"
        return mtype, session, seq, send_time, msg

    def _fresh(self, seq: int, send_time: float, now: float) -> Optional[str]:
        if seq <= self._last_seq:
            return "replay"
        if (now - send_time) - self._min_delay > self.max_age:
            return "stale"
        return None

    def _commit(self, seq: int, send_time: float, now: float) -> None:
        self._last_seq = seq
        self._min_delay = min(self._min_delay, now - send_time)
        self.peer_send_time, self.peer_recv_time = send_time, now
        self.session_received += 1

    def _start_session(self, session: int, client_nonce: bytes, server_nonce: bytes):
        c2r, r2c = session_keys(self._psk, client_nonce, server_nonce, session)
        self.session, self._last_seq, self._min_delay = session, 0, float("inf")
        self.session_received = 0
        return c2r, r2c

    def _accept(self, parsed, now) -> Received:
        mtype, session, seq, send_time, msg = parsed
        self._commit(seq, send_time, now)
        self.accepted[mtype.name] += 1
        return Received(mtype, session, seq, send_time, msg)


class ClientEndpoint(_Endpoint):
    """The client's (planner's) end of the link.

    Parameters
    ----------
    psk : bytes
        The 32-byte pre-shared key.
    max_age : float, optional
        Staleness bound, s (see the module docstring).
    """

    _accepts = frozenset({MsgType.HELLO_ACK, MsgType.FEEDBACK})

    def __init__(self, psk: bytes, *, max_age: float = DEFAULT_MAX_AGE):
        super().__init__(psk, max_age=max_age)
        self._pending: Optional[bytes] = None

    def hello(self, now: float, wall_time: float) -> bytes:
        """A HELLO with a fresh nonce (it replaces any pending one). ``now``: monotonic s."""
        self._pending = os.urandom(NONCE_SIZE)
        return self._seal(Hello(self._pending, float(wall_time)), now, self._base_c2r, 0)

    def seal(self, msg: Union[Plan, Stop], now: float) -> bytes:
        """A PLAN or STOP datagram of the current session (ValueError without one)."""
        if not self.session or not isinstance(msg, (Plan, Stop)):
            raise ValueError("PLAN and STOP need an established session")
        return self._seal(msg, now, self._send_key, self.session)

    def _key_for(self, mtype, session):
        if mtype == MsgType.HELLO_ACK:
            return self._base_r2c if session else None
        return self._recv_key if session and session == self.session else None

    def open(self, data, now: float) -> Optional[Received]:
        """Check and decode one datagram (``now``: monotonic s); None if dropped.

        A HELLO_ACK answering the pending HELLO establishes its session.
        """
        parsed = self._parse(data, self._key_for)
        if isinstance(parsed, str):
            return self._drop(parsed)
        mtype, session, seq, send_time, msg = parsed
        if mtype == MsgType.HELLO_ACK:
            if self._pending is None or not hmac.compare_digest(msg.client_nonce,
                                                                self._pending):
                return self._drop("replay")
            c2r, r2c = self._start_session(session, msg.client_nonce, msg.server_nonce)
            self._send_key, self._recv_key, self._pending = c2r, r2c, None
        else:
            why = self._fresh(seq, send_time, now)
            if why:
                return self._drop(why)
        return self._accept(parsed, now)


class RobotEndpoint(_Endpoint):
    """The robot's (server's) end of the link; one session at a time.

    A HELLO with a valid MAC, a nonce never seen and a plausible wall time
    starts a new session at once (replacing the current one); answer it with
    :meth:`ack`. Parameters as for :class:`ClientEndpoint`.
    """

    _accepts = frozenset({MsgType.HELLO, MsgType.PLAN, MsgType.STOP})

    def __init__(self, psk: bytes, *, max_age: float = DEFAULT_MAX_AGE, nonce_memory: int = 4096):
        super().__init__(psk, max_age=max_age)
        self._seen: deque = deque(maxlen=nonce_memory)
        self._seen_set: set = set()
        self._ack: Optional[HelloAck] = None

    def _key_for(self, mtype, session):
        if mtype == MsgType.HELLO:
            return None if session else self._base_c2r
        return self._recv_key if session and session == self.session else None

    def _remember(self, nonce: bytes) -> None:
        if len(self._seen) == self._seen.maxlen:
            self._seen_set.discard(self._seen[0])
        self._seen.append(nonce)
        self._seen_set.add(nonce)

    def open(self, data, now: float, wall_time: float) -> Optional[Received]:
        """Check and decode one datagram; None if dropped.

        Parameters
        ----------
        data : bytes
        now : float
            Monotonic clock, s.
        wall_time : float
            Unix time, s (judges a HELLO's freshness).
        """
        parsed = self._parse(data, self._key_for)
        if isinstance(parsed, str):
            return self._drop(parsed)
        mtype, session, seq, send_time, msg = parsed
        if mtype == MsgType.HELLO:
            if msg.client_nonce in self._seen_set:
                return self._drop("replay")
            if abs(wall_time - msg.wall_time) > HELLO_MAX_SKEW:
                return self._drop("stale")
            self._remember(msg.client_nonce)
            sid = self.session
            while sid in (0, self.session):
                sid = int.from_bytes(os.urandom(4), "big")
            self._ack = HelloAck(msg.client_nonce, os.urandom(NONCE_SIZE))
            c2r, r2c = self._start_session(sid, msg.client_nonce, self._ack.server_nonce)
            self._recv_key, self._send_key = c2r, r2c
            parsed = (mtype, sid, seq, send_time, msg)
        else:
            why = self._fresh(seq, send_time, now)
            if why:
                return self._drop(why)
        return self._accept(parsed, now)

    def ack(self, now: float) -> bytes:
        """The HELLO_ACK of the current session (ValueError before any HELLO)."""
        if self._ack is None:
            raise ValueError("no HELLO to answer")
        return self._seal(self._ack, now, self._base_r2c, self.session)

    def seal(self, msg: Feedback, now: float) -> bytes:
        """A FEEDBACK datagram of the current session (ValueError without one)."""
        if not self.session or not isinstance(msg, Feedback):
            raise ValueError("FEEDBACK needs an established session")
        return self._seal(msg, now, self._send_key, self.session)
