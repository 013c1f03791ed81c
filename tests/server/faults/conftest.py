"""The fault tests start embody-server with the e2e suite's fixtures (tests/server/e2e/conftest.py):
the real binary on 127.0.0.1 with an ephemeral port, stopped when each test ends, its log checked
for sanitizer reports. Pass the binary with --server or EMBODY_SERVER."""
from probe import e2e_fixtures

pytest_addoption = e2e_fixtures.pytest_addoption
server_binary = e2e_fixtures.server_binary
start_server = e2e_fixtures.start_server
