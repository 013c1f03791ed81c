"""A minimal asyncio WebSocket client for the fault tests: many connections in one process cost
little (no per-message parsing once a connection only drains its frames), and the source address
can be chosen (127.0.0.0/8), so a storm of clients is not one address's worth of pending
connections. Speaks just enough of RFC 6455 and docs/protocol.md: the upgrade with the embody.v1
subprotocol, masked client frames, whole server frames, the close frame's code."""
import asyncio
import base64
import json
import os
import struct

SUBPROTOCOL = "embody.v1"
OP_TEXT, OP_BINARY, OP_CLOSE, OP_PING, OP_PONG = 0x1, 0x2, 0x8, 0x9, 0xA


class Refused(Exception):
    """The upgrade was answered with something other than 101 (the status line is the message)."""


def frame(opcode, payload):
    """One masked, unfragmented client frame."""
    if isinstance(payload, str):
        payload = payload.encode()
    n = len(payload)
    head = bytes([0x80 | opcode])
    if n < 126:
        head += bytes([0x80 | n])
    elif n < 65536:
        head += bytes([0x80 | 126]) + struct.pack(">H", n)
    else:
        head += bytes([0x80 | 127]) + struct.pack(">Q", n)
    key = os.urandom(4)
    masked = bytes(b ^ key[i % 4] for i, b in enumerate(payload))
    return head + key + masked


def join_text(room, name):
    return json.dumps({"type": "join", "version": 1, "room": room, "name": name,
                       "profile": {"sex": "female", "mass_kg": 65}})


def standing_pose(seq, t, x=0.0, z=0.0):
    """The binary pose (protocol.md §4): HMD at 1.65 m, controllers at the hips."""
    out = struct.pack("<BBBBId", 1, 1, 0b111, 0, seq, t)
    for dx, y, dz in ((0.0, 1.65, 0.0), (-0.25, 1.0, -0.15), (0.25, 1.0, -0.15)):
        out += struct.pack("<7f", x + dx, y, z + dz, 0.0, 0.0, 0.0, 1.0)
    return out


class Connection:
    """One WebSocket connection over asyncio streams."""

    def __init__(self, reader, writer):
        self.reader = reader
        self.writer = writer
        self.close_code = None  # the server's close code, once its close frame arrived

    @classmethod
    async def open(cls, port, host="127.0.0.1", path="/v1/avatar", source=None, timeout=5.0):
        local = (source, 0) if source else None
        reader, writer = await asyncio.wait_for(
            asyncio.open_connection(host, port, local_addr=local), timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        writer.write((f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
                      f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                      f"Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: {SUBPROTOCOL}\r\n"
                      "\r\n").encode())
        try:
            head = await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), timeout)
        except BaseException:
            writer.close()
            raise
        status = head.split(b"\r\n", 1)[0].decode(errors="replace")
        if " 101 " not in status + " ":
            writer.close()
            raise Refused(status)
        return cls(reader, writer)

    def send(self, opcode, payload):
        self.writer.write(frame(opcode, payload))

    def send_text(self, text):
        self.send(OP_TEXT, text)

    def send_binary(self, data):
        self.send(OP_BINARY, data)

    async def recv(self):
        """(opcode, payload) of the next data or close frame (pings are answered)."""
        while True:
            b0, b1 = await self.reader.readexactly(2)
            n = b1 & 0x7F
            if n == 126:
                (n,) = struct.unpack(">H", await self.reader.readexactly(2))
            elif n == 127:
                (n,) = struct.unpack(">Q", await self.reader.readexactly(8))
            payload = await self.reader.readexactly(n)
            opcode = b0 & 0x0F
            if opcode == OP_PING:
                self.send(OP_PONG, payload)
                continue
            if opcode == OP_CLOSE:
                self.close_code = struct.unpack(">H", payload[:2])[0] if len(payload) >= 2 else 1005
            return opcode, payload

    async def recv_type(self, want, timeout=5.0):
        """The next text message whose JSON type is `want` (frames and others skipped)."""
        async def wait():
            while True:
                opcode, payload = await self.recv()
                if opcode == OP_CLOSE:
                    raise ConnectionError(f"closed with {self.close_code} waiting for {want}")
                if opcode == OP_TEXT:
                    message = json.loads(payload)
                    if message.get("type") == want:
                        return message
        return await asyncio.wait_for(wait(), timeout)

    async def drain(self):
        """Reads and discards everything until the connection ends (a cheap reading client)."""
        try:
            while await self.reader.read(1 << 16):
                pass
        except (ConnectionError, OSError):
            pass

    def abort(self):
        """Drops the TCP connection without a closing handshake (a client that vanishes)."""
        transport = self.writer.transport
        if transport is not None and not transport.is_closing():
            transport.abort()

    async def close(self):
        """A closing handshake (1000), then the TCP close."""
        try:
            self.send(OP_CLOSE, struct.pack(">H", 1000))
            await asyncio.wait_for(self.writer.drain(), 1.0)
        except (ConnectionError, OSError, asyncio.TimeoutError):
            pass
        self.writer.close()
