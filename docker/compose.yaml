# A local multiplayer session: the server and a few replay bots walking real motion capture.
#   docker compose -f docker/compose.yaml up --build     then open http://127.0.0.1:8080/
# The server listens on all interfaces inside its container, but the port is published on the
# host's loopback only, so nothing outside this machine can reach it.
version: "3.8"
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
