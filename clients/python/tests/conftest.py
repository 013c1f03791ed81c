import json
import os
import pathlib

import pytest

VECTORS = pathlib.Path(os.environ.get(
    "EMBODY_PROTO_VECTORS_DIR", pathlib.Path(__file__).resolve().parents[3] / "proto" / "vectors"))


@pytest.fixture(scope="session")
def vectors_dir() -> pathlib.Path:
    return VECTORS


def load_index() -> dict:
    return json.loads((VECTORS / "index.json").read_text())
