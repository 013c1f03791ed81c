# Embody image: a build stage that runs the very scripts `make test` runs (scripts/bootstrap, then the
# `ci` preset through the Makefile), and a slim runtime stage with the server, the web viewer and
# the replay tool. Build from the repository root:
#   docker build -f docker/Dockerfile -t embody .
# node:20-bookworm is Debian 12 with Node.js 20 (Vite needs Node >= 20.19; Debian 12's own nodejs
# is 18), the same Node major the project's machines use (scripts/versions.env).
FROM node:20-bookworm AS build
ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update && apt-get install -y --no-install-recommends make ca-certificates \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# Same recipe as CI: bootstrap installs the pinned Debian, npm and PyPI dependencies, then the ci
# preset is configured and built; the web viewer is bundled into clients/web/dist.
RUN make build PRESET=ci && (cd clients/web && npm run build)

# The room-affine gateway of the scaled Compose session (docker/nginx): Debian's nginx with
# docker/nginx/embody-gateway.conf.in, rendered at start from its arguments: the listen port, then
# one host:port per embody-server. Build it with --target gateway; the runtime below stays the
# default target.
FROM debian:12-slim AS gateway
RUN apt-get update && apt-get install -y --no-install-recommends nginx \
    && rm -rf /var/lib/apt/lists/* && mkdir -p /var/lib/embody-gateway
COPY docker/nginx/embody-gateway.conf.in docker/nginx/render-gateway-conf /etc/embody-gateway/
EXPOSE 8080
ENTRYPOINT ["/bin/sh", "-c", "/etc/embody-gateway/render-gateway-conf /etc/embody-gateway/embody-gateway.conf.in /var/lib/embody-gateway/embody-gateway.conf \"$@\" && exec nginx -p /var/lib/embody-gateway -c /var/lib/embody-gateway/embody-gateway.conf -e stderr -g 'daemon off;'", "gateway"]
CMD ["8080", "server-1:8080", "server-2:8080", "server-3:8080"]

FROM debian:12-slim AS runtime
RUN apt-get update && apt-get install -y --no-install-recommends \
      libssl3 libhidapi-hidraw0 curl ca-certificates \
    && rm -rf /var/lib/apt/lists/* && useradd --system --uid 10001 embody
COPY --from=build /src/build/ci/server/embody-server /usr/local/bin/
COPY --from=build /src/build/ci/clients/replay/embody-replay /usr/local/bin/
COPY --from=build /src/clients/web/dist /usr/share/embody/web
COPY --from=build /src/data/mocap /usr/share/embody/mocap
USER embody
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=2s --retries=3 CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["embody-server"]
CMD ["--listen", "0.0.0.0", "--port", "8080", "--allow-insecure-public", \
     "--web-root", "/usr/share/embody/web", "--mocap-dir", "/usr/share/embody/mocap"]
