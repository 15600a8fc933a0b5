"""The handshake with a Dask scheduler named by ``--scheduler``, bounded in time and size (internal).

``distributed.Client`` bounds only the TCP connect by its timeout: a peer that accepts the
connection and then never answers (a plain HTTP server) makes it wait for good, and one that
answers garbage makes it read a frame length from the garbage and allocate that much
(``MemoryError``). Before the client connects, :func:`probe` opens its own connection to a
``tcp://`` address (or ``HOST:PORT``), sends the handshake a Dask client sends, and requires
within the timeout an answer of at most :data:`MAX_HANDSHAKE` bytes that decodes as a Dask
handshake. Other schemes (``tls://``, ``inproc://``, ``ucx://``) are not probed.
"""

from __future__ import annotations

import asyncio
import socket
import struct
import sys
import time

#: the largest handshake answer accepted, in bytes (a scheduler's is about a hundred)
MAX_HANDSHAKE = 64 * 1024


class NotAScheduler(Exception):
    """The peer does not answer as a Dask scheduler: the message says what it did."""


def probe(address: str, timeout: float) -> None:
    """Check that ``address`` answers the Dask handshake within ``timeout`` seconds, with a small answer.

    Parameters
    ----------
    address : str
        The scheduler's address (``tcp://HOST:PORT`` or ``HOST:PORT``; other schemes are
        not probed).
    timeout : float
        Seconds for the connect and the handshake together.

    Raises
    ------
    NotAScheduler
        No connection, no answer in time, an answer too long, or one that is not a Dask
        handshake (the message says which).
    """
    from distributed.comm import parse_address, parse_host_port

    scheme, loc = parse_address(address)
    if scheme != "tcp":
        return
    host, port = parse_host_port(loc)
    deadline = time.monotonic() + timeout
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except OSError as exc:
        raise NotAScheduler(f"no connection ({exc.strerror or exc})") from None
    with sock:
        try:
            sock.sendall(_handshake())
            (size,) = struct.unpack("Q", _read(sock, 8, deadline))
            if size > MAX_HANDSHAKE:
                raise NotAScheduler("an answer too long for a Dask handshake")
            body = _read(sock, size, deadline)
        except socket.timeout:
            raise NotAScheduler(f"no Dask handshake within {timeout:g} s") from None
        except OSError as exc:
            raise NotAScheduler(f"the connection failed during the handshake ({exc.strerror or exc})") from None
    if not isinstance(_decode(body), dict):
        raise NotAScheduler("an answer that is not a Dask handshake")


def _read(sock: socket.socket, n: int, deadline: float) -> bytes:
    """Exactly ``n`` bytes from ``sock`` before ``deadline`` (socket.timeout when late, OSError when closed)."""
    chunks, got = [], 0
    while got < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise socket.timeout
        sock.settimeout(left)
        chunk = sock.recv(min(n - got, 65536))
        if not chunk:
            raise ConnectionResetError(0, "closed by the peer")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _handshake() -> bytes:
    """The bytes a Dask client sends first on a TCP connection (its handshake information)."""
    from pickle import HIGHEST_PROTOCOL

    from distributed.comm.tcp import _add_frames_header
    from distributed.comm.utils import to_frames

    msg = {"compression": None, "python": tuple(sys.version_info)[:3], "pickle-protocol": HIGHEST_PROTOCOL}
    frames = asyncio.run(to_frames(msg, allow_offload=False))
    return b"".join(bytes(f) for f in _add_frames_header(frames)[0])


def _decode(body: bytes):
    """The message of a handshake answer's body, or None when it does not decode."""
    from distributed.comm.utils import from_frames
    from distributed.protocol.utils import unpack_frames

    try:
        frames = unpack_frames(body)
        return asyncio.run(from_frames(frames, deserialize=False, allow_offload=False))
    except Exception:  # garbage of any kind: not a handshake
        return None
