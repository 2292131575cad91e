"""The keys of the UDP robot bridge: the pre-shared key file and the keys derived from it.

From the 32-byte pre-shared key ``psk`` each direction has its own key,
``K_c2r = HMAC(psk, "client->robot")`` and ``K_r2c = HMAC(psk, "robot->client")``
(:func:`direction_keys`; a datagram reflected back at its sender fails the MAC).
After the handshake, each session has keys bound to both fresh nonces and the
session id, ``HMAC(K_dir, "session" | client_nonce | server_nonce | session_id)``
(:func:`session_keys`). :func:`load_key` reads the key file. The datagrams that
carry the MACs are :mod:`pursuit_ocp.bridge.messages`.
"""

from __future__ import annotations

import hashlib
import hmac
import struct
from pathlib import Path

from ..errors import KeyFileError

__all__ = ["KEY_SIZE", "KEY_HINT", "load_key", "direction_keys", "session_keys"]

KEY_SIZE = 32
#: How to make a key (for error messages).
KEY_HINT = (
    "make a 32-byte pre-shared key with `head -c 32 /dev/urandom > robot.key` (or "
    "python -c \"import os; open('robot.key', 'wb').write(os.urandom(32))\"), give the "
    "same file to both ends with --key-file robot.key and keep it private"
)


def direction_keys(psk: bytes) -> tuple[bytes, bytes]:
    """``(K_c2r, K_r2c)``: the per-direction keys derived from the pre-shared key."""
    return (
        hmac.new(psk, b"client->robot", hashlib.sha256).digest(),
        hmac.new(psk, b"robot->client", hashlib.sha256).digest(),
    )


def session_keys(
    psk: bytes, client_nonce: bytes, server_nonce: bytes, session: int
) -> tuple[bytes, bytes]:
    """``(c2r, r2c)`` keys of one session, bound to both nonces and the session id."""
    ctx = b"session" + client_nonce + server_nonce + struct.pack("!I", session)
    c2r, r2c = (hmac.new(k, ctx, hashlib.sha256).digest() for k in direction_keys(psk))
    return c2r, r2c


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
        raise KeyFileError(
            f"cannot read key file {path}: {exc.strerror or exc}; {KEY_HINT}"
        ) from None
    if len(key) != KEY_SIZE:
        raise KeyFileError(
            f"key file {path} holds {len(key)} bytes, expected exactly {KEY_SIZE}; {KEY_HINT}"
        )
    return key
