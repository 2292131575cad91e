"""The bridge's wire protocol: round trips, fuzzing, bit flips, replay and reflection."""

import hashlib
import hmac
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pursuit_ocp.bridge.keys import KEY_SIZE, direction_keys, load_key, session_keys
from pursuit_ocp.bridge.messages import (
    HEADER,
    MAC_SIZE,
    MAGIC,
    MAX_SAMPLES,
    REASONS,
    VERSION,
    Feedback,
    Mode,
    MsgType,
    Plan,
    Stop,
    encode,
    seal_datagram,
)
from pursuit_ocp.bridge.protocol import ClientEndpoint, RobotEndpoint
from pursuit_ocp.errors import KeyFileError

KEY = bytes(range(KEY_SIZE))
WALL = 1.8e9
FUZZ = dict(deadline=None, database=None, derandomize=True, suppress_health_check=list(HealthCheck))


def _plan(plan_id=1, t0=0.0, n=5, v=1.0):
    t = t0 + 0.05 * np.arange(n)
    return Plan(
        plan_id,
        1.8,
        t0,
        np.column_stack([t, 1 + v * (t - t0), np.full(n, 2.0), np.zeros(n), np.full(n, v)]),
    )


def _feedback(robot, now):
    return Feedback(
        t=0.5,
        x=1.0,
        y=2.0,
        theta=0.3,
        v=1.2,
        omega=-0.1,
        e_along=0.01,
        e_lat=-0.02,
        echo_time=robot.peer_send_time,
        echo_delay=now - robot.peer_recv_time,
        plan_id=1,
        mode=int(Mode.TRACKING),
        n_received=robot.session_received,
        rejects=tuple(robot.rejects[r] for r in REASONS),
    )


def _pair(now=100.0):
    """A client and a robot endpoint with an established session."""
    client, robot = ClientEndpoint(KEY), RobotEndpoint(KEY)
    assert robot.open(client.hello(now, WALL), now, WALL).type == MsgType.HELLO
    assert client.open(robot.ack(now), now).type == MsgType.HELLO_ACK
    assert client.session == robot.session != 0
    return client, robot


def _datagrams():
    """One valid datagram of every type, with the endpoint (and time) that accepts it."""
    now = 100.0
    client, robot = ClientEndpoint(KEY), RobotEndpoint(KEY)
    hello = client.hello(now, WALL)
    out = [("hello", hello, RobotEndpoint(KEY), now)]
    robot.open(hello, now, WALL)
    waiting, answering = ClientEndpoint(KEY), RobotEndpoint(KEY)
    answering.open(waiting.hello(now, WALL), now, WALL)
    out.append(("ack", answering.ack(now), waiting, now))  # a client waiting for this ack
    client.open(robot.ack(now), now)
    out.append(("plan", client.seal(_plan(), now + 0.01), robot, now + 0.011))
    out.append(("stop", client.seal(Stop(), now + 0.01), robot, now + 0.011))
    out.append(("feedback", robot.seal(_feedback(robot, now), now + 0.02), client, now + 0.021))
    return out


def _open(ep, data, now):
    return ep.open(data, now, WALL) if isinstance(ep, RobotEndpoint) else ep.open(data, now)


def test_round_trip_of_every_message():
    client, robot = _pair()
    plan = _plan(plan_id=7, t0=3.0, n=MAX_SAMPLES)
    rx = robot.open(client.seal(plan, 100.1), 100.1, WALL)
    assert rx.type == MsgType.PLAN and rx.message.plan_id == 7
    assert rx.message.t_base == 3.0 and rx.message.samples.shape == (MAX_SAMPLES, 5)
    assert np.allclose(rx.message.samples, plan.samples, atol=1e-6)
    fb = _feedback(robot, 100.2)
    got = client.open(robot.seal(fb, 100.2), 100.2).message
    assert got.mode == Mode.TRACKING and got.n_received == 2 and got.rejects == fb.rejects
    assert got.x == fb.x and abs(got.v - fb.v) < 1e-6
    assert isinstance(robot.open(client.seal(Stop(), 100.3), 100.3, WALL).message, Stop)
    assert sum(robot.rejects.values()) == sum(client.rejects.values()) == 0
    assert len(client.seal(_plan(n=MAX_SAMPLES), 100.4)) <= 1472  # one Ethernet frame


def test_keys_are_per_direction_and_bound_to_both_nonces():
    c2r, r2c = direction_keys(KEY)
    assert c2r != r2c
    a = session_keys(KEY, b"a" * 16, b"b" * 16, 5)
    assert a[0] != a[1]
    assert a != session_keys(KEY, b"c" * 16, b"b" * 16, 5)
    assert a != session_keys(KEY, b"a" * 16, b"c" * 16, 5)
    assert a != session_keys(KEY, b"a" * 16, b"b" * 16, 6)


@pytest.mark.parametrize("name", ["hello", "ack", "plan", "stop", "feedback"])
def test_every_single_bit_flip_is_rejected(name):
    _, data, ep, now = next(d for d in _datagrams() if d[0] == name)
    for bit in range(8 * len(data)):
        bad = bytearray(data)
        bad[bit // 8] ^= 1 << (bit % 8)
        assert _open(ep, bytes(bad), now) is None, f"bit {bit} of {name}"
    assert sum(ep.rejects.values()) == 8 * len(data)
    assert set(ep.rejects) <= set(REASONS)
    assert _open(ep, data, now) is not None  # the original still passes


def test_replays_are_rejected():
    client, robot = _pair()
    first, second = client.seal(_plan(1), 100.1), client.seal(_plan(2), 100.2)
    assert robot.open(second, 100.2, WALL) is not None
    assert robot.open(first, 100.21, WALL) is None  # older sequence number
    assert robot.open(second, 100.22, WALL) is None  # the same one again
    assert robot.rejects["replay"] == 2
    fb = robot.seal(_feedback(robot, 100.3), 100.3)
    assert client.open(fb, 100.3) is not None and client.open(fb, 100.31) is None
    assert client.rejects["replay"] == 1


def test_replayed_handshakes_are_rejected():
    client, robot = ClientEndpoint(KEY), RobotEndpoint(KEY)
    hello = client.hello(100.0, WALL)
    assert robot.open(hello, 100.0, WALL) is not None
    ack = robot.ack(100.0)
    session = robot.session
    assert robot.open(hello, 100.5, WALL) is None and robot.session == session
    assert robot.rejects["replay"] == 1  # the session was not reset
    assert client.open(ack, 100.0) is not None
    assert client.open(ack, 100.1) is None  # no HELLO pending any more
    assert client.rejects["replay"] == 1
    late = ClientEndpoint(KEY).hello(100.0, WALL - 3600)  # a HELLO from an hour ago
    assert robot.open(late, 100.6, WALL) is None and robot.rejects["stale"] == 1


def test_reflected_datagrams_are_rejected():
    client, robot = _pair()
    feedback = robot.seal(_feedback(robot, 100.1), 100.1)
    assert robot.open(feedback, 100.1, WALL) is None  # back at its sender
    plan = client.seal(_plan(), 100.2)
    assert client.open(plan, 100.2) is None
    assert robot.rejects["type"] == client.rejects["type"] == 1
    # a robot-keyed datagram with a client message type: the direction keys differ
    mtype, payload = encode(_plan())
    forged = seal_datagram(robot.send_key, mtype, robot.session, 3, 100.3, payload)
    assert robot.open(forged, 100.3, WALL) is None and robot.rejects["mac"] == 1


def test_old_session_datagrams_are_rejected():
    client, robot = _pair()
    old_plan = client.seal(_plan(), 100.1)
    old_feedback = robot.seal(_feedback(robot, 100.1), 100.1)
    robot.open(client.hello(101.0, WALL), 101.0, WALL)  # re-handshake
    client.open(robot.ack(101.0), 101.0)
    assert robot.open(old_plan, 101.1, WALL) is None
    assert client.open(old_feedback, 101.1) is None
    assert robot.rejects["session"] == client.rejects["session"] == 1
    assert robot.open(client.seal(_plan(), 101.2), 101.2, WALL) is not None


def test_delayed_datagrams_are_stale():
    client, robot = _pair()
    assert robot.open(client.seal(_plan(), 100.1), 100.1, WALL) is not None
    held = client.seal(_plan(), 100.2)  # held back in the network
    assert robot.open(held, 100.2 + robot.max_age + 0.05, WALL) is None
    assert robot.rejects["stale"] == 1
    assert robot.open(client.seal(_plan(), 101.0), 101.0, WALL) is not None


def _forge(key, mtype, session, seq, payload, send_time=100.1):
    """A correctly sealed datagram with an arbitrary payload."""
    body = HEADER.pack(MAGIC, VERSION, mtype, session, seq, send_time, len(payload)) + payload
    return body + hmac.new(key, body, hashlib.sha256).digest()


def test_authentic_nonsense_payloads_are_rejected():
    client, robot = _pair()
    good = _plan(n=3)
    for samples in (
        good.samples[::-1],
        np.full((3, 5), np.nan),
        np.zeros((0, 5)),
        np.zeros((MAX_SAMPLES + 1, 5)),
    ):
        with pytest.raises(ValueError):  # the encoder refuses them
            client.seal(Plan(1, 1.8, 0.0, samples), 100.1)
    payload = bytearray(client.seal(good, 100.1)[HEADER.size : -MAC_SIZE])
    payload[18 + 28 : 18 + 32] = struct.pack("!f", -1.0)  # sample times out of order
    nan_cap = bytearray(client.seal(good, 100.1)[HEADER.size : -MAC_SIZE])
    nan_cap[4:8] = struct.pack("!f", float("nan"))
    for i, bad in enumerate((payload, nan_cap)):
        forged = _forge(client.send_key, MsgType.PLAN, robot.session, 50 + i, bytes(bad))
        assert robot.open(forged, 100.1, WALL) is None
    fb = bytearray(robot.seal(_feedback(robot, 100.1), 100.1)[HEADER.size : -MAC_SIZE])
    fb[64] = 9  # no such mode
    forged = _forge(robot.send_key, MsgType.FEEDBACK, robot.session, 50, bytes(fb))
    assert client.open(forged, 100.1) is None
    assert robot.rejects["payload"] == 2 and client.rejects["payload"] == 1


def test_key_files(tmp_path):
    with pytest.raises(KeyFileError, match="head -c 32 /dev/urandom"):
        load_key(None)
    short = tmp_path / "short.key"
    short.write_bytes(b"x" * 31)
    with pytest.raises(KeyFileError, match="31 bytes, expected exactly 32"):
        load_key(short)
    with pytest.raises(KeyFileError, match="cannot read"):
        load_key(tmp_path / "missing.key")
    good = tmp_path / "robot.key"
    good.write_bytes(KEY)
    assert load_key(good) == KEY


# ------------------------------------------------------------------ fuzzing
# Hypothesis draws 2,500 examples per test; each example derives 10 datagrams from its
# draw (hypothesis's own overhead is ~50x the decoder's), so every test offers >= 25,000
# datagrams to both endpoints: >= 1e5 datagrams in all, counted and asserted.

_ENDPOINTS = _pair()
_VALID = [d[1] for d in _datagrams()]
_EXAMPLES, _PER_TEST = 2_500, 25_000


def _offer(datagrams, count):
    """Every datagram to both endpoints: nothing raises, every drop is counted."""
    client, robot = _ENDPOINTS
    for data in datagrams:
        before = sum(robot.rejects.values()) + sum(client.rejects.values())
        r1, r2 = robot.open(data, 100.5, WALL), client.open(data, 100.5)
        assert r1 is None or r1.type in (MsgType.HELLO, MsgType.PLAN, MsgType.STOP)
        assert r2 is None or r2.type in (MsgType.HELLO_ACK, MsgType.FEEDBACK)
        after = sum(robot.rejects.values()) + sum(client.rejects.values())
        assert after - before == (r1 is None) + (r2 is None)
        count[0] += 1


def _fuzz(strategy, derive):
    count = [0]

    @settings(max_examples=_EXAMPLES, **FUZZ)
    @given(strategy)
    def run(drawn):
        _offer(derive(drawn), count)

    run()
    assert count[0] >= _PER_TEST


def test_fuzz_random_bytes():
    def derive(data):
        typed = [MAGIC + bytes([VERSION, t]) + data for t in range(7)]
        return [data, data[::-1], data[: len(data) // 2]] + typed

    _fuzz(st.binary(max_size=400), derive)


def test_fuzz_plausible_headers():
    fields = st.tuples(
        st.integers(0, 7),
        st.sampled_from([0, 1, _ENDPOINTS[0].session]),
        st.integers(0, 2**64 - 1),
        st.floats(),
        st.integers(0, 2**16 - 1),
        st.binary(max_size=1500),
    )

    def derive(f):
        mtype, session, seq, send_time, length, rest = f
        out = []
        for n in (length, len(rest) - MAC_SIZE, 0, 18, 109):
            for tail in (rest, rest[: n + MAC_SIZE]):
                out.append(
                    HEADER.pack(
                        MAGIC, VERSION, mtype, session, seq, send_time, max(0, min(n, 2**16 - 1))
                    )
                    + tail
                )
        return out

    _fuzz(fields, derive)


def test_fuzz_mutated_datagrams():
    edits = st.tuples(
        st.lists(st.tuples(st.integers(0, 2000), st.integers(0, 255)), min_size=1, max_size=4),
        st.integers(-40, 40),
    )

    def derive(e):
        changes, resize = e
        out = []
        for data in _VALID:
            buf = bytearray(data)
            for pos, val in changes:
                buf[pos % len(buf)] = val
            out.append(bytes(buf))
            out.append(bytes(buf[: len(buf) + resize] if resize < 0 else buf + bytes(resize)))
        return out

    _fuzz(edits, derive)


def test_fuzz_authentic_random_payloads():
    """Correctly sealed garbage: the payload checks must not raise either."""
    client, robot = _ENDPOINTS
    plans = st.builds(
        lambda pid, cap, tb, n, raw: struct.pack("!IfdH", pid, cap, tb, n) + raw[: 28 * n],
        st.integers(0, 2**32 - 1),
        st.floats(width=32),
        st.floats(),
        st.integers(0, MAX_SAMPLES + 1),
        st.binary(min_size=28 * (MAX_SAMPLES + 1), max_size=28 * (MAX_SAMPLES + 1)),
    )
    payloads = st.one_of(
        plans, st.binary(max_size=MAX_SAMPLES * 28 + 18), st.binary(min_size=109, max_size=109)
    )

    def derive(p):
        cuts = sorted({0, 18, 109, len(p) // 3, len(p) // 2, max(len(p) - 28, 0), len(p)})
        out = [
            _forge(robot.send_key, MsgType.FEEDBACK, client.session, 2**63, p, 100.5),
            _forge(client.send_key, MsgType.STOP, client.session, 2**63, p, 100.5),
        ]
        out += [
            _forge(client.send_key, MsgType.PLAN, client.session, 2**63, p[:c], 100.5) for c in cuts
        ]
        return out + [
            _forge(client.send_key, MsgType.PLAN, client.session, 2**63, p, float("nan"))
        ] * (10 - len(out))

    _fuzz(payloads, derive)
