#!/usr/bin/env python3
"""Accept pressure: a slowloris of N sockets (each sends an unfinished HTTP request, one header
byte a second) while a hammer sends GET /healthz on fresh connections, W at a time, and counts
each answer: 200, reset by the server, or another failure. The slowloris' sources are
127.0.0.2 .. (--per-address each) unless --same-address puts them on the hammer's 127.0.0.1.

  tests/server/faults/slowloris.py --server build/ci/server/embody-server --sockets 400
Prints the counts; exit status 0 when no /healthz was reset or failed."""
import argparse
import asyncio
import sys
import time

import probe


async def slow_socket(port, source, stop):
    """One slowloris connection until `stop` is set or the server cuts it; True when cut."""
    try:
        reader, writer = await asyncio.open_connection("127.0.0.1", port, local_addr=(source, 0))
    except OSError:
        return True
    try:
        writer.write(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
        while not stop.is_set():
            writer.write(b"a")
            await writer.drain()
            try:
                if await asyncio.wait_for(reader.read(1), 1.0) == b"":
                    return True  # the server closed it
            except asyncio.TimeoutError:
                pass
        return False
    except (ConnectionError, OSError):
        return True
    finally:
        writer.close()


async def healthz(port, timeout=5.0):
    """One GET /healthz on a fresh connection: "ok", "reset" or "failed: ..."."""
    try:
        reader, writer = await asyncio.wait_for(asyncio.open_connection("127.0.0.1", port), timeout)
    except ConnectionResetError:
        return "reset"
    except (OSError, asyncio.TimeoutError) as e:
        return f"failed: connect {e!r}"
    try:
        writer.write(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
        answer = await asyncio.wait_for(reader.read(), timeout)
    except ConnectionResetError:
        return "reset"
    except (OSError, asyncio.TimeoutError) as e:
        return f"failed: {e!r}"
    finally:
        writer.close()
    if answer == b"":
        return "reset"  # accepted, then closed (RST with linger 0 reads as an empty answer too)
    if answer.startswith(b"HTTP/1.1 200"):
        return "ok"
    return "failed: " + answer.split(b"\r\n", 1)[0].decode(errors="replace")


async def pressure(port, sockets, per_address, same_address, requests, workers, health_port=None):
    """Runs the slowloris and the hammer together; returns (answer counts, slow sockets cut)."""
    stop = asyncio.Event()
    sources = [("127.0.0.1" if same_address else f"127.0.0.{2 + i // per_address}")
               for i in range(sockets)]
    slow = [asyncio.create_task(slow_socket(port, s, stop)) for s in sources]
    await asyncio.sleep(1.0)  # all connected and dribbling
    counts = {}
    queue = iter(range(requests))

    async def worker():
        for _ in queue:
            answer = await healthz(health_port or port)
            counts[answer] = counts.get(answer, 0) + 1

    await asyncio.gather(*(worker() for _ in range(workers)))
    stop.set()
    cut = sum(await asyncio.gather(*slow))
    return counts, cut


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--server", required=True)
    ap.add_argument("--sockets", type=int, default=400)
    ap.add_argument("--per-address", type=int, default=16)
    ap.add_argument("--same-address", action="store_true")
    ap.add_argument("--requests", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=8)
    args = ap.parse_args(argv)
    server = probe.Server(args.server, ["--log-level", "warn"])
    try:
        start = time.monotonic()
        counts, cut = asyncio.run(pressure(server.port, args.sockets, args.per_address,
                                           args.same_address, args.requests, args.workers))
        refused = {k: v for k, v in probe.metrics(server.port).items()
                   if k.startswith("embody_handshakes_refused")}
    finally:
        server.stop()
    print(f"slowloris: {args.sockets} slow sockets "
          f"({'all from 127.0.0.1' if args.same_address else f'{args.per_address} per address'}),"
          f" {args.requests} GET /healthz, {args.workers} at a time, "
          f"{time.monotonic() - start:.1f} s: {counts}; slow sockets cut by the server: {cut}; "
          f"refused: {refused or 'none'}")
    bad = sum(v for k, v in counts.items() if k != "ok")
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
