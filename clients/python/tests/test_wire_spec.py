"""embody_client/wire.py is generated from proto/spec/wire.json by proto/tools/gen_wire.py: the
committed file must be exactly what the generator makes today, so an edit to the spec without
regenerating fails here (and in ctest and vitest)."""

import importlib.util
import json
import pathlib

import embody_client
from embody_client import wire

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _generator():
    spec = importlib.util.spec_from_file_location("gen_wire", ROOT / "proto/tools/gen_wire.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_wire_py_is_what_the_generator_makes_from_the_spec():
    gen = _generator()
    made = gen.outputs(ROOT)[gen.WIRE_PY]
    assert pathlib.Path(wire.__file__).read_text(encoding="utf-8") == made, (
        "clients/python/embody_client/wire.py differs from proto/spec/wire.json: "
        "run proto/tools/gen_wire.py")


def test_the_package_exports_the_spec_values():
    spec = json.loads((ROOT / "proto/spec/wire.json").read_text(encoding="utf-8"))
    for c in spec["limits"]["constants"]:
        assert getattr(embody_client, c["name"].upper()) == c["value"], c["name"]
    assert embody_client.JOINT_NAMES == tuple(j["name"] for j in spec["humanoid"]["joints"])
    assert embody_client.CloseCode.IDLE_TIMEOUT == 4902
