"""A small asyncio WebSocket client for tests and scripting (``websockets`` package).

    async with EmbodyClient("ws://127.0.0.1:8080", room="lobby", name="bot") as c:
        welcome = c.welcome
        await c.send_pose(seq=1, t=0.0, hmd=((0, 1.6, 0), (0, 0, 0, 1)))
        frame = await c.next_frame()

Binary frames and JSON messages are decoded with this package's codec; anything that fails to
decode raises ``DecodeError``.
"""

from __future__ import annotations

import asyncio
from typing import Any
from urllib.parse import quote

import websockets

from .binary import decode_frame, encode_pose_binary
from .text import decode_server_text, encode_text, make_join
from .wire import ENDPOINT_PATH, MAX_SERVER_MESSAGE_BYTES, SUBPROTOCOL

Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]


def endpoint_url(base: str, token: str | None = None) -> str:
    """``ws://host:port`` -> ``ws://host:port/v1/avatar[?token=...]``."""
    url = base.rstrip("/") + ENDPOINT_PATH
    return f"{url}?token={quote(token, safe='')}" if token else url


class EmbodyClient:
    """Connects, joins, and then sends poses and receives frames and control messages."""

    def __init__(self, base_url: str, room: str, name: str, *, sex: str = "female",
                 mass_kg: float = 70.0, height_m: float | None = None, token: str | None = None,
                 origin: str | None = None, open_timeout: float = 5.0):
        self.url = endpoint_url(base_url, token)
        self.join_message = make_join(room, name, sex, mass_kg, height_m, token)
        self.origin = origin
        self.open_timeout = open_timeout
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
        first = await asyncio.wait_for(self._control.get(), self.open_timeout)
        if first.get("type") != "welcome":
            raise RuntimeError(f"expected welcome, got {first}")
        self.welcome = first
        return first

    async def _read(self) -> None:
        try:
            async for message in self.ws:
                if isinstance(message, bytes):
                    await self._frames.put(decode_frame(message))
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
