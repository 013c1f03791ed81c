# Capability checks, sourced by scripts/bootstrap and by the suites that need each tool.
# A package being installed is not proof that the tool works (clang-14 installs without the
# runtime libFuzzer links against), so each check runs the tool once on something tiny. On failure
# it prints what failed and the Debian package that brings the missing piece, and returns 1.
#
#   cap_libfuzzer   clang++-14 compiles, links and runs a one-line libFuzzer + ASan + UBSan program
#   cap_browser     headless Chromium starts and renders a data: URL
#   cap_node        Node.js is new enough for the web client's toolchain (scripts/versions.env)
#   cap_compose     docker-compose parses a compose file
#   cap_nginx       nginx accepts the gateway configuration (docker/nginx)

cap_say() { printf 'capability: %s\n' "$*" >&2; }

cap_libfuzzer() {
  local dir status=0
  dir=$(mktemp -d "${TMPDIR:-/tmp}/embody-cap-fuzz.XXXXXX")
  if ! command -v clang++-14 >/dev/null 2>&1; then
    cap_say "clang++-14 not found: install Debian packages clang-14 and libclang-rt-14-dev"
    rm -rf "$dir"; return 1
  fi
  printf '%s\n' '#include <cstddef>' '#include <cstdint>' \
    'extern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }' >"$dir/one.cpp"
  if ! clang++-14 -fsanitize=fuzzer,address,undefined "$dir/one.cpp" -o "$dir/one" >"$dir/log" 2>&1; then
    cap_say "clang++-14 cannot link a libFuzzer+ASan+UBSan program: install Debian package libclang-rt-14-dev"
    sed -n '1,3p' "$dir/log" >&2; status=1
  elif ! "$dir/one" -runs=1 >"$dir/log" 2>&1; then
    cap_say "a one-line libFuzzer program built but does not run:"; tail -n 5 "$dir/log" >&2; status=1
  fi
  rm -rf "$dir"; return "$status"
}

cap_browser() {
  local dir out status=0
  if [[ ! -x /usr/bin/chromium ]]; then
    cap_say "/usr/bin/chromium not found: install Debian package chromium"; return 1
  fi
  dir=$(mktemp -d "${TMPDIR:-/tmp}/embody-cap-browser.XXXXXX")
  out=$(timeout 60 /usr/bin/chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$dir" --dump-dom 'data:text/html,<p>embody-browser-ok</p>' 2>"$dir.log") || status=$?
  if [[ $out != *embody-browser-ok* ]]; then
    cap_say "headless chromium did not render a page (exit $status): reinstall Debian package chromium"
    tail -n 5 "$dir.log" >&2; status=1
  else
    status=0
  fi
  rm -rf "$dir" "$dir.log"; return "$status"
}

# The smallest Node.js version the web client's toolchain runs on (Vite's engines field).
cap_node_version_ok() {  # VERSION (e.g. v20.20.2) MIN (e.g. 20.19)
  local have=${1#v} min=$2
  [[ $(printf '%s\n%s\n' "$min" "$have" | sort -V | head -n 1) == "$min" ]]
}

cap_node() {
  local have
  have=$(node --version 2>/dev/null || true)
  if [[ -z $have ]]; then
    cap_say "node not found: run scripts/bootstrap (it installs Node.js ${EMBODY_NODE_MIN:-20.19}+ into .venv)"
    return 1
  fi
  if ! cap_node_version_ok "$have" "${EMBODY_NODE_MIN:-20.19}"; then
    cap_say "node $have is older than ${EMBODY_NODE_MIN:-20.19}: run scripts/bootstrap"
    return 1
  fi
}

cap_compose() {
  local dir status=0
  if ! command -v docker-compose >/dev/null 2>&1; then
    cap_say "docker-compose not found: install Debian package docker-compose"; return 1
  fi
  dir=$(mktemp -d "${TMPDIR:-/tmp}/embody-cap-compose.XXXXXX")
  printf 'services:\n  one:\n    image: scratch\n' >"$dir/compose.yaml"
  docker-compose -f "$dir/compose.yaml" config --quiet >"$dir/log" 2>&1 ||
    { cap_say "docker-compose cannot parse a compose file:"; tail -n 3 "$dir/log" >&2; status=1; }
  rm -rf "$dir"; return "$status"
}

# nginx accepts the gateway's configuration (docker/nginx/embody-gateway.conf.in, rendered for one
# server): the upstream hash, proxy and map modules are there and the syntax is this version's.
cap_nginx() {
  local dir nginx_bin status=0
  nginx_bin=$(command -v nginx 2>/dev/null || true)
  [[ -z $nginx_bin && -x /usr/sbin/nginx ]] && nginx_bin=/usr/sbin/nginx
  if [[ -z $nginx_bin ]]; then
    cap_say "nginx not found: install Debian package nginx"; return 1
  fi
  dir=$(mktemp -d "${TMPDIR:-/tmp}/embody-cap-nginx.XXXXXX")
  if ! docker/nginx/render-gateway-conf docker/nginx/embody-gateway.conf.in "$dir/gw.conf" \
         127.0.0.1:1 127.0.0.1:2 >"$dir/log" 2>&1 ||
     ! "$nginx_bin" -t -q -p "$dir" -c "$dir/gw.conf" -e stderr >"$dir/log" 2>&1; then
    cap_say "nginx does not accept docker/nginx/embody-gateway.conf.in:"; tail -n 3 "$dir/log" >&2; status=1
  fi
  rm -rf "$dir"; return "$status"
}
