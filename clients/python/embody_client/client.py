"""A small asyncio WebSocket client for tests and scripting (``websockets`` package).

    async with EmbodyClient("ws://127.0.0.1:8080", room="lobby", name="bot") as c:
        welcome = c.welcome
        await c.send_pose(seq=1, t=0.0, hmd=((0, 1.6, 0), (0, 0, 0, 1)))
        frame = await c.next_frame()

Binary frames and JSON messages are decoded with this package's codec; anything that fails to
decode raises ``DecodeError``.

After a close the client may come back: ``should_reconnect(c.close_code)`` says whether trying
again can help (protocol.md §8: 1001 going away, 41xx, 42xx, transport failures), and
``await c.reconnect()`` opens a new connection to the same room with exponential backoff and jitter
(``Backoff``), so clients cut off together do not return in lock step.
"""

from __future__ import annotations

import asyncio
import random
import time
from typing import Any
from urllib.parse import quote

import websockets

from .binary import decode_frame, encode_pose_binary
from .text import decode_server_text, encode_text, make_join
from .wire import (ENDPOINT_PATH, MAX_SERVER_MESSAGE_BYTES, ROOM_QUERY_KEY, SUBPROTOCOL,
                   close_allows_reconnect)

Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]


def endpoint_url(base: str, token: str | None = None, room: str | None = None) -> str:
    """``ws://host:port`` -> ``ws://host:port/v1/avatar[?room=...][&token=...]``.

    The room in the URL lets a room-affine gateway (nginx ``hash $arg_room``) route the upgrade
    before the first message (protocol.md §1); the join must then name the same room.
    """
    url = base.rstrip("/") + ENDPOINT_PATH
    query = []
    if room is not None:
        query.append(f"{ROOM_QUERY_KEY}={quote(room, safe='')}")
    if token:
        query.append(f"token={quote(token, safe='')}")
    return url + ("?" + "&".join(query) if query else "")


def should_reconnect(close_code: int | None) -> bool:
    """True when connecting again unchanged may succeed (protocol.md §8).

    ``None`` (no close frame: the connection failed or dropped) may; otherwise the spec's rule for
    the code (``wire.close_allows_reconnect``, generated from proto/spec/wire.json, the same in
    every client): 1001 going away, 1011, 41xx overload, 42xx server errors and 4902 idle timeout
    may; 1000, 1002, 1007, 1008, 1009, the 40xx client errors, 4900 left and 4901 replaced will
    not.
    """
    return close_code is None or close_allows_reconnect(close_code)


class Backoff:
    """Exponential reconnect delay with jitter, as the C++ client's (clients/cpp backoff.h).

    ``next()`` is ``min(max_s, initial_s * factor**n)`` scaled by a uniform factor in
    ``[1 - jitter, 1]``, n counting the calls since ``reset()``. Seconds.
    """

    def __init__(self, initial_s: float = 0.25, max_s: float = 10.0, factor: float = 2.0,
                 jitter: float = 0.2, rng: random.Random | None = None):
        if initial_s <= 0 or max_s < initial_s or factor < 1 or not 0 <= jitter < 1:
            raise ValueError("Backoff: need 0 < initial_s <= max_s, factor >= 1, 0 <= jitter < 1")
        self.initial_s, self.max_s, self.factor, self.jitter = initial_s, max_s, factor, jitter
        self.rng = rng or random.Random()
        self.attempt = 0

    def next(self) -> float:
        delay = min(self.max_s, self.initial_s * self.factor ** self.attempt)
        self.attempt += 1
        return delay * (1.0 - self.jitter * self.rng.random())

    def reset(self) -> None:
        self.attempt = 0


class EmbodyClient:
    """Connects, joins, and then sends poses and receives frames and control messages."""

    def __init__(self, base_url: str, room: str, name: str, *, sex: str = "female",
                 mass_kg: float = 70.0, height_m: float | None = None, token: str | None = None,
                 origin: str | None = None, open_timeout: float = 5.0,
                 decode_frames: bool = True):
        self.url = endpoint_url(base_url, token, room)
        self.room = room
        self.join_message = make_join(room, name, sex, mass_kg, height_m, token)
        self.origin = origin
        self.open_timeout = open_timeout
        # False: next_frame() returns the frame's bytes (peek_frame_bodies reads them cheaply),
        # for one process watching many sockets.
        self.decode_frames = decode_frames
        self.ws: Any = None
        self.welcome: dict | None = None
        self.messages: list[dict] = []   # control messages other than welcome, in order
        self._frames: asyncio.Queue = asyncio.Queue()
        self._control: asyncio.Queue = asyncio.Queue()
        self._reader: asyncio.Task | None = None

    async def connect(self) -> dict:
        """Opens the socket, sends join and waits for welcome (returned)."""
        kwargs: dict[str, Any] = {"subprotocols": [SUBPROTOCOL], "max_size": MAX_SERVER_MESSAGE_BYTES,
                                  "open_timeout": self.open_timeout}
        if self.origin is not None:
            kwargs["origin"] = self.origin
        self.ws = await websockets.connect(self.url, **kwargs)
        await self.ws.send(encode_text(self.join_message))
        self._reader = asyncio.create_task(self._read())
        # The welcome, unless the server closes first (then there is no point waiting for it).
        first_message = asyncio.ensure_future(self._control.get())
        done, _ = await asyncio.wait({first_message, self._reader}, timeout=self.open_timeout,
                                     return_when=asyncio.FIRST_COMPLETED)
        if first_message not in done:
            first_message.cancel()
            if self._reader in done:
                raise ConnectionError(f"closed before the welcome: {self.close_code}")
            raise asyncio.TimeoutError("no welcome within open_timeout")
        first = first_message.result()
        if first.get("type") != "welcome":
            raise RuntimeError(f"expected welcome, got {first}")
        self.welcome = first
        return first

    async def wait_closed(self) -> int | None:
        """Waits until the connection ends; returns its close code (None: no close frame)."""
        if self._reader is not None:
            await self._reader
        return self.close_code

    async def reconnect(self, backoff: Backoff | None = None, give_up_after_s: float = 30.0) -> dict:
        """Drops the current connection (no leave) and connects again to the same URL and room,
        waiting ``backoff.next()`` before each attempt, until a welcome (returned) or
        ``give_up_after_s`` (then the last error is raised). Frames and messages not yet read
        are discarded: they belong to the connection that ended.
        """
        backoff = backoff or Backoff()
        deadline = time.monotonic() + give_up_after_s
        await self.close(leave=False)
        while True:
            await asyncio.sleep(backoff.next())
            self._frames, self._control = asyncio.Queue(), asyncio.Queue()
            self.welcome = None
            try:
                welcome = await self.connect()
                backoff.reset()
                return welcome
            except (OSError, asyncio.TimeoutError, websockets.WebSocketException,
                    ConnectionError) as e:
                await self.close(leave=False)
                if time.monotonic() >= deadline:
                    raise ConnectionError(f"reconnect gave up after {give_up_after_s} s: {e}") from e

    async def _read(self) -> None:
        try:
            async for message in self.ws:
                if isinstance(message, bytes):
                    await self._frames.put(decode_frame(message) if self.decode_frames
                                           else message)
                else:
                    decoded = decode_server_text(message)
                    if decoded["type"] != "welcome":
                        self.messages.append(decoded)
                    await self._control.put(decoded)
        except websockets.ConnectionClosed:
            pass

    @property
    def avatar_id(self) -> int | None:
        return self.welcome["avatar_id"] if self.welcome else None

    @property
    def close_code(self) -> int | None:
        return self.ws.close_code if self.ws is not None else None

    async def send_pose(self, seq: int, t: float, hmd: Pose | None = None,
                        left: Pose | None = None, right: Pose | None = None,
                        binary: bool = True) -> None:
        pose: dict[str, Any] = {"type": "pose", "seq": seq, "t": t}
        for name, value in (("hmd", hmd), ("left", left), ("right", right)):
            if value is not None:
                pose[name] = {"p": list(value[0]), "q": list(value[1])}
        await self.ws.send(encode_pose_binary(pose) if binary else encode_text(pose))

    async def send(self, message: dict) -> None:
        await self.ws.send(encode_text(message))

    async def next_frame(self, timeout: float = 5.0) -> dict:
        return await asyncio.wait_for(self._frames.get(), timeout)

    async def next_message(self, timeout: float = 5.0) -> dict:
        return await asyncio.wait_for(self._control.get(), timeout)

    async def close(self, leave: bool = True) -> None:
        if self.ws is None:
            return
        try:
            if leave:
                await self.send({"type": "leave"})
            await self.ws.close()
        except websockets.ConnectionClosed:
            pass
        if self._reader is not None:
            await self._reader

    async def __aenter__(self) -> "EmbodyClient":
        await self.connect()
        return self

    async def __aexit__(self, *exc) -> None:
        await self.close()
