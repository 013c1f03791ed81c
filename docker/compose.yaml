# A local multiplayer session: the server and a few replay bots walking real motion capture.
#   docker compose -f docker/compose.yaml up --build     then open http://127.0.0.1:8080/
# The scaled session (profile "scaled"): nginx as the room-affine gateway in front of three
# servers, with bots in four rooms; docs/operations.md, "Many servers":
#   docker compose -f docker/compose.yaml --profile scaled up --build
#   then open http://127.0.0.1:8081/?room=plaza&autoconnect=1
# (the profile adds to the default services: the single server above runs beside it on :8080).
# Servers listen on all interfaces inside their containers, but ports are
# published on the host's loopback only, so nothing outside this machine can reach them.
version: "3.8"

x-server: &server
  image: embody:local
  healthcheck:
    test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/readyz"]
    interval: 5s
    timeout: 2s
    retries: 3
  # SIGTERM drains (1001 to every client, which reconnects through the gateway); the server exits
  # within 5 s.
  stop_grace_period: 10s

# A server behind the gateway sees every client at the gateway's one address, so the cap on
# connections not yet joined per address (--max-pending-per-address, 32) would throttle a room's
# reconnect after a drain: behind a gateway it is raised to the total cap (512).
x-gateway-server-command: &gateway-server-command
  ["--listen", "0.0.0.0", "--port", "8080", "--allow-insecure-public",
   "--web-root", "/usr/share/embody/web", "--mocap-dir", "/usr/share/embody/mocap",
   "--max-pending-per-address", "512"]

x-scaled-bots: &scaled-bots
  image: embody:local
  profiles: ["scaled"]
  depends_on:
    gateway:
      condition: service_started
  entrypoint: ["embody-replay"]
  # embody-replay reconnects by itself (1001 from a draining server: backoff, then the gateway
  # sends it to the room's new server); a restart covers a gateway that was not up yet.
  restart: on-failure

services:
  server:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: embody:local
    ports:
      - "127.0.0.1:8080:8080"
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/healthz"]
      interval: 10s
      timeout: 2s
      retries: 3
  bots:
    image: embody:local
    depends_on:
      server:
        condition: service_healthy
    entrypoint: ["embody-replay"]
    command: ["--url", "ws://server:8080/v1/avatar", "--room", "lobby", "--users", "4",
              "--loop", "/usr/share/embody/mocap/cc_006_01_walk.bvh",
              "/usr/share/embody/mocap/cc_007_06_walk.bvh"]

  # ---- The scaled session (profile "scaled") ----
  server-1:
    <<: *server
    profiles: ["scaled"]
    command: *gateway-server-command
    build:
      context: ..
      dockerfile: docker/Dockerfile
  server-2:
    <<: *server
    profiles: ["scaled"]
    command: *gateway-server-command
  server-3:
    <<: *server
    profiles: ["scaled"]
    command: *gateway-server-command
  gateway:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: gateway
    image: embody-gateway:local
    profiles: ["scaled"]
    # The listen port, then every server (render-gateway-conf): hash $arg_room over the three.
    command: ["8080", "server-1:8080", "server-2:8080", "server-3:8080"]
    depends_on:
      server-1:
        condition: service_healthy
      server-2:
        condition: service_healthy
      server-3:
        condition: service_healthy
    ports:
      - "127.0.0.1:8081:8080"
  # Bots in four rooms through the gateway: each room lands on one server, the rooms spread over
  # the three (GET /v1/rooms on each server shows which).
  bots-plaza:
    <<: *scaled-bots
    command: ["--url", "ws://gateway:8080/v1/avatar", "--room", "plaza", "--users", "3",
              "--loop", "/usr/share/embody/mocap/cc_006_01_walk.bvh"]
  bots-hall:
    <<: *scaled-bots
    command: ["--url", "ws://gateway:8080/v1/avatar", "--room", "hall", "--users", "3",
              "--loop", "/usr/share/embody/mocap/cc_007_06_walk.bvh"]
  bots-garden:
    <<: *scaled-bots
    command: ["--url", "ws://gateway:8080/v1/avatar", "--room", "garden", "--users", "3",
              "--loop", "/usr/share/embody/mocap/cc_006_01_walk.bvh"]
  bots-attic:
    <<: *scaled-bots
    command: ["--url", "ws://gateway:8080/v1/avatar", "--room", "attic", "--users", "3",
              "--loop", "/usr/share/embody/mocap/cc_007_06_walk.bvh"]
