"""The two ends of the bridge's link: handshake, sessions, replay and staleness windows.

Pure code: no sockets and no clocks (every time is passed in), so it can be
tested, fuzzed and reasoned about on its own. :mod:`pursuit_ocp.bridge.client`
(the client) and :mod:`pursuit_ocp.bridge.server` (the robot) put it on a
socket; the datagrams themselves are :mod:`pursuit_ocp.bridge.messages`.

Keys: from the 32-byte pre-shared key ``psk`` each direction has its own key
(:func:`~pursuit_ocp.bridge.keys.direction_keys`), so a datagram reflected
back at its sender fails the MAC. The handshake (HELLO, HELLO_ACK) is
authenticated with those; everything after it with session keys bound to both
fresh nonces and the session id
(:func:`~pursuit_ocp.bridge.keys.session_keys`), so a datagram of an old
session is useless in a new one.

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

import hmac
import os
from collections import Counter, deque
from typing import Optional, Union

from .keys import KEY_SIZE, direction_keys, session_keys
from .messages import (
    DEFAULT_MAX_AGE,
    HEADER,
    HELLO_MAX_SKEW,
    MAC_SIZE,
    MAGIC,
    NONCE_SIZE,
    VERSION,
    Feedback,
    Hello,
    HelloAck,
    Message,
    MsgType,
    Plan,
    Received,
    Stop,
    decode,
    encode,
    finite,
    length_fits,
    mac,
    seal_datagram,
)

__all__ = ["ClientEndpoint", "RobotEndpoint"]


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
        self.session = 0  # 0: no session
        self._send_key: Optional[bytes] = None
        self._recv_key: Optional[bytes] = None
        self._seq = 0  # own direction, strictly increasing, never reset
        self._last_seq = 0  # the peer's, in the current session
        self._min_delay = float("inf")  # min (receive time - peer send time) this session
        #: Send time (peer clock) and receive time (own clock) of the last accepted datagram.
        self.peer_send_time = 0.0
        self.peer_recv_time = 0.0
        #: Datagrams accepted in the current session.
        self.session_received = 0

    @property
    def send_key(self) -> Optional[bytes]:
        """The 32-byte key this end seals the current session's datagrams with (None before
        a session). For tools that must forge authentic datagrams, such as tests of the
        receiver's payload checks (:func:`~pursuit_ocp.bridge.messages.seal_datagram`)."""
        return self._send_key

    def _seal(self, msg: Message, now: float, key: bytes, session: int) -> bytes:
        mtype, payload = encode(msg)
        self._seq += 1
        return seal_datagram(key, mtype, session, self._seq, now, payload)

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
        if length != len(data) - HEADER.size - MAC_SIZE or not length_fits(mtype, length):
            return "length"
        key = key_for(mtype, session)
        if key is None:
            return "session"
        body, tag = data[:-MAC_SIZE], data[-MAC_SIZE:]
        if not hmac.compare_digest(tag, mac(key, body)):
            return "mac"
        msg = decode(mtype, body[HEADER.size :]) if finite(send_time) else None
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
        key = self._send_key  # set whenever a session is
        if not self.session or key is None or not isinstance(msg, (Plan, Stop)):
            raise ValueError("PLAN and STOP need an established session")
        return self._seal(msg, now, key, self.session)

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
            self._drop(parsed)
            return None
        mtype, session, seq, send_time, msg = parsed
        if mtype == MsgType.HELLO_ACK:
            if self._pending is None or not hmac.compare_digest(msg.client_nonce, self._pending):
                self._drop("replay")
                return None
            c2r, r2c = self._start_session(session, msg.client_nonce, msg.server_nonce)
            self._send_key, self._recv_key, self._pending = c2r, r2c, None
        else:
            why = self._fresh(seq, send_time, now)
            if why:
                self._drop(why)
                return None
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
            self._drop(parsed)
            return None
        mtype, session, seq, send_time, msg = parsed
        if mtype == MsgType.HELLO:
            if msg.client_nonce in self._seen_set:
                self._drop("replay")
                return None
            if abs(wall_time - msg.wall_time) > HELLO_MAX_SKEW:
                self._drop("stale")
                return None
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
                self._drop(why)
                return None
        return self._accept(parsed, now)

    def ack(self, now: float) -> bytes:
        """The HELLO_ACK of the current session (ValueError before any HELLO)."""
        if self._ack is None:
            raise ValueError("no HELLO to answer")
        return self._seal(self._ack, now, self._base_r2c, self.session)

    def seal(self, msg: Feedback, now: float) -> bytes:
        """A FEEDBACK datagram of the current session (ValueError without one)."""
        key = self._send_key  # set whenever a session is
        if not self.session or key is None or not isinstance(msg, Feedback):
            raise ValueError("FEEDBACK needs an established session")
        return self._seal(msg, now, key, self.session)
