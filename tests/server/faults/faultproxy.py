"""A TCP proxy on 127.0.0.1 that puts network faults on the connections through it, in the
spirit of toxiproxy's toxics (docs/dependencies.md says why this is not toxiproxy): added
latency, a bandwidth limit, a stall (bytes from the server are held, never delivered, while the
connection stays open) and a reset (both sides dropped with RST). The fault can change while a
connection is open; it applies to the server-to-client direction, where the frames go."""
import asyncio
import socket
import struct
import time


class FaultProxy:
    def __init__(self, upstream_port):
        self.upstream_port = upstream_port
        self.latency_s = 0.0
        self.bytes_per_s = None  # None: unlimited
        self.stalled = False
        self._connections = []
        self._server = None
        self.port = None

    async def start(self):
        self._server = await asyncio.start_server(self._accept, "127.0.0.1", 0)
        self.port = self._server.sockets[0].getsockname()[1]
        return self

    async def stop(self):
        self.reset()
        self._server.close()
        await self._server.wait_closed()

    def reset(self):
        """Drops every connection through the proxy at once, with RST on both sides."""
        for client, upstream in self._connections:
            for writer in (client, upstream):
                sock = writer.get_extra_info("socket")
                if sock is not None:
                    try:
                        sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER,
                                        struct.pack("ii", 1, 0))
                    except OSError:
                        pass
                writer.transport.abort()
        self._connections.clear()

    async def _accept(self, client_reader, client_writer):
        try:
            # A small receive buffer towards the server: a stall backs up into the server's
            # socket within a few frames, as a client that stops reading would.
            sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            sock.setblocking(False)
            await asyncio.get_running_loop().sock_connect(sock, ("127.0.0.1", self.upstream_port))
            up_reader, up_writer = await asyncio.open_connection(sock=sock, limit=4096)
        except OSError:
            client_writer.close()
            return
        self._connections.append((client_writer, up_writer))
        await asyncio.gather(self._pipe(client_reader, up_writer, faulty=False),
                             self._pipe(up_reader, client_writer, faulty=True),
                             return_exceptions=True)

    async def _pipe(self, reader, writer, faulty):
        try:
            while True:
                data = await reader.read(16384)
                if not data:
                    break
                if faulty:
                    await self._delay(len(data))
                    while self.stalled:  # held: the peer's socket stays open and silent
                        await asyncio.sleep(0.05)
                writer.write(data)
                await writer.drain()
        except (ConnectionError, OSError):
            pass
        finally:
            writer.transport.abort()

    async def _delay(self, n):
        wait = self.latency_s
        if self.bytes_per_s:
            wait += n / self.bytes_per_s
        if wait > 0:
            await asyncio.sleep(wait)


class FrameClock:
    """Reads frames from a connection as long as it is open, keeping their arrival times, so a
    test can ask for the frame rate and the inter-frame gaps of any window afterwards."""

    def __init__(self, conn):
        self.times = []
        self._task = asyncio.create_task(self._read(conn))

    async def _read(self, conn):
        import rawws
        try:
            while True:
                opcode, _ = await conn.recv()
                if opcode == rawws.OP_CLOSE:
                    return
                if opcode == rawws.OP_BINARY:
                    self.times.append(time.monotonic())
        except (ConnectionError, OSError, asyncio.IncompleteReadError):
            pass

    def window(self, start, end):
        """(frames per second, p99 inter-frame gap in ms) of the frames in [start, end)."""
        times = [t for t in self.times if start <= t < end]
        gaps = sorted((b - a) * 1000 for a, b in zip(times, times[1:]))
        p99 = gaps[min(len(gaps) - 1, int(0.99 * len(gaps)))] if gaps else float("inf")
        return len(times) / (end - start), p99

    def stop(self):
        self._task.cancel()
