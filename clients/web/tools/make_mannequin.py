#!/usr/bin/env python3
"""Builds the viewer's default avatar: a mannequin of capsules, balls and boxes, rigidly skinned to
the VRM humanoid rig, written as a VRM (binary glTF, GLB).

Usage:
  make_mannequin.py                      write clients/web/public/avatars/mannequin.vrm (VRM 1.0)
                                         and clients/web/test/fixtures/mannequin-vrm0.vrm (VRM 0.x)
  make_mannequin.py --check              regenerate both in memory, fail unless the committed files
                                         are byte-identical and parse as the rig they should be
  make_mannequin.py --out DIR            write both into DIR instead

Only the Python standard library: the file is plain glTF 2.0 JSON plus one binary buffer.

The rig is the 22 joints of docs/conventions.md with VRM names, in the rest pose of the server's
default humanoid (core/src/skeleton.cpp `humanoid_rest_offsets`, male default proportions) at
1.70 m: a T-pose facing +Z with the avatar's left on +X, every node rotation identity. The VRM 1.0
file keeps that frame (VRM 1.0 faces +Z); the VRM 0.x file is the same body turned 180 degrees
about +Y, since VRM 0.x models face -Z. Each primitive is bound to one joint with weight 1 (rigid
skinning: a segment from a joint to its child moves with that joint, balls cover the joints), so
the model bends cleanly without weight painting.
"""
from __future__ import annotations

import argparse
import json
import math
import struct
import sys
from pathlib import Path

STATURE_M = 1.70

JOINTS = [
    ("hips", -1), ("spine", 0), ("chest", 1), ("upperChest", 2), ("neck", 3), ("head", 4),
    ("leftShoulder", 3), ("leftUpperArm", 6), ("leftLowerArm", 7), ("leftHand", 8),
    ("rightShoulder", 3), ("rightUpperArm", 10), ("rightLowerArm", 11), ("rightHand", 12),
    ("leftUpperLeg", 0), ("leftLowerLeg", 14), ("leftFoot", 15), ("leftToes", 16),
    ("rightUpperLeg", 0), ("rightLowerLeg", 18), ("rightFoot", 19), ("rightToes", 20),
]
J = {name: i for i, (name, _) in enumerate(JOINTS)}

# The male default proportions (fractions of stature) of core's HumanoidProportions.
P = dict(eye_height=0.936, chin_height=0.870, shoulder_height=0.818, hip_height=0.530,
         knee_height=0.285, ankle_height=0.039, shoulder_width=0.259, hip_width=0.191,
         upper_arm_length=0.186, forearm_length=0.146, hand_length=0.108, foot_length=0.152,
         eye_forward=0.055, upper_trunk_share=0.401, middle_trunk_share=0.357, neck_height=0.818)


def rest_positions(h: float) -> list[tuple[float, float, float]]:
    """Model-space joint positions (m) of the default humanoid, as core computes them."""
    pos: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)] * len(JOINTS)
    trunk = (P["neck_height"] - P["hip_height"]) * h
    upper = P["upper_trunk_share"] * trunk
    middle = P["middle_trunk_share"] * trunk
    lower = trunk - upper - middle
    hip_y = P["hip_height"] * h
    pos[J["hips"]] = (0.0, hip_y, 0.0)
    pos[J["spine"]] = (0.0, hip_y + lower, 0.0)
    pos[J["chest"]] = (0.0, hip_y + lower + middle, 0.0)
    pos[J["upperChest"]] = (0.0, hip_y + lower + middle + 0.5 * upper, 0.0)
    neck_y = hip_y + lower + middle + upper
    pos[J["neck"]] = (0.0, neck_y, 0.0)
    pos[J["head"]] = (0.0, P["chin_height"] * h, 0.0)
    half_shoulders = 0.5 * P["shoulder_width"] * h
    half_hips = 0.25 * P["hip_width"] * h
    for side, s in (("left", 1.0), ("right", -1.0)):
        arm_y = P["shoulder_height"] * h
        pos[J[side + "Shoulder"]] = (s * 0.2 * half_shoulders, neck_y - 0.02 * h, 0.0)
        pos[J[side + "UpperArm"]] = (s * half_shoulders, arm_y, 0.0)
        elbow_x = s * (half_shoulders + P["upper_arm_length"] * h)
        pos[J[side + "LowerArm"]] = (elbow_x, arm_y, 0.0)
        pos[J[side + "Hand"]] = (elbow_x + s * P["forearm_length"] * h, arm_y, 0.0)
        pos[J[side + "UpperLeg"]] = (s * half_hips, hip_y, 0.0)
        pos[J[side + "LowerLeg"]] = (s * half_hips, P["knee_height"] * h, 0.0)
        pos[J[side + "Foot"]] = (s * half_hips, P["ankle_height"] * h, 0.0)
        pos[J[side + "Toes"]] = (s * half_hips, 0.3 * P["ankle_height"] * h,
                                 0.55 * P["foot_length"] * h)
    return pos


# ---- Geometry: each part is (joint index, material index, positions, normals, indices) ----

def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _norm(v):
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return (v[0] / n, v[1] / n, v[2] / n) if n > 0 else (0.0, 1.0, 0.0)


def _basis_from_y(d):
    """An orthonormal basis (x, y, z) whose y is the unit vector d; x stays near world +X for a
    vertical d, so cross-section scales (sx, sz) mean width and depth on the trunk."""
    y = _norm(d)
    ref = (0.0, 0.0, 1.0) if abs(y[2]) < 0.9 else (1.0, 0.0, 0.0)
    x = _norm((ref[1] * y[2] - ref[2] * y[1], ref[2] * y[0] - ref[0] * y[2],
               ref[0] * y[1] - ref[1] * y[0]))
    z = (x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0])
    return x, y, z


def capsule(a, b, r, sx=1.0, sz=1.0, radial=14, rings=5):
    """A capsule from point a to point b of radius r, its cross-section scaled by sx, sz."""
    ax, ay, az = _basis_from_y(_sub(b, a))
    length = math.dist(a, b)
    pos, nrm, idx = [], [], []
    # Latitudes from the bottom pole to the top pole; the equator is doubled (one per end).
    lats = [(-math.pi / 2 + math.pi / 2 * k / rings, 0.0) for k in range(rings + 1)]
    lats += [(math.pi / 2 * k / rings, length) for k in range(rings + 1)]
    for lat, y0 in lats:
        for m in range(radial + 1):
            lon = 2 * math.pi * m / radial
            lx, ly, lz = math.cos(lat) * math.cos(lon), math.sin(lat), math.cos(lat) * math.sin(lon)
            px, py, pz = lx * r * sx, y0 + ly * r, lz * r * sz
            nx, ny, nz = _norm((lx / sx, ly, lz / sz))
            pos.append(tuple(a[i] + ax[i] * px + ay[i] * py + az[i] * pz for i in range(3)))
            nrm.append(tuple(ax[i] * nx + ay[i] * ny + az[i] * nz for i in range(3)))
    row = radial + 1
    for k in range(len(lats) - 1):
        for m in range(radial):
            i0, i1 = k * row + m, (k + 1) * row + m
            idx += [i0, i1, i0 + 1, i0 + 1, i1, i1 + 1]
    return pos, nrm, idx


def ellipsoid(c, rx, ry, rz, radial=18, rings=12):
    pos, nrm, idx = [], [], []
    for k in range(rings + 1):
        lat = -math.pi / 2 + math.pi * k / rings
        for m in range(radial + 1):
            lon = 2 * math.pi * m / radial
            lx, ly, lz = math.cos(lat) * math.cos(lon), math.sin(lat), math.cos(lat) * math.sin(lon)
            pos.append((c[0] + lx * rx, c[1] + ly * ry, c[2] + lz * rz))
            nrm.append(_norm((lx / rx, ly / ry, lz / rz)))
    row = radial + 1
    for k in range(rings):
        for m in range(radial):
            i0, i1 = k * row + m, (k + 1) * row + m
            idx += [i0, i1, i0 + 1, i0 + 1, i1, i1 + 1]
    return pos, nrm, idx


def box(lo, hi):
    pos, nrm, idx = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = (axis + 1) % 3, (axis + 2) % 3
            n = [0.0, 0.0, 0.0]
            n[axis] = sign
            base = len(pos)
            for cu, cv in ((0, 0), (1, 0), (1, 1), (0, 1)):
                p = [0.0, 0.0, 0.0]
                p[axis] = hi[axis] if sign > 0 else lo[axis]
                p[u] = hi[u] if cu else lo[u]
                p[v] = hi[v] if cv else lo[v]
                pos.append(tuple(p))
                nrm.append(tuple(n))
            quad = [0, 1, 2, 0, 2, 3] if sign > 0 else [0, 2, 1, 0, 3, 2]
            idx += [base + q for q in quad]
    return pos, nrm, idx


BODY, JOINT, VISOR = 0, 1, 2


def parts(pos):
    """Every part of the mannequin: (joint, material, (positions, normals, indices))."""
    h = STATURE_M
    out = []

    def at(name):
        return pos[J[name]]

    def add(joint, material, geom):
        out.append((J[joint], material, geom))

    hips, spine, chest, upper, neck, head = (at(n) for n in
                                             ("hips", "spine", "chest", "upperChest", "neck", "head"))
    add("hips", BODY, capsule((0, hips[1] - 0.03, 0), (0, spine[1] - 0.02, 0), 0.11, 1.35, 0.85))
    add("spine", BODY, capsule(spine, chest, 0.10, 1.25, 0.82))
    add("chest", BODY, capsule(chest, upper, 0.11, 1.35, 0.85))
    add("upperChest", BODY, capsule(upper, (0, neck[1] - 0.06, 0), 0.11, 1.45, 0.82))
    add("neck", BODY, capsule(neck, head, 0.045))
    eye_y = P["eye_height"] * h
    # The top of the head is the stature (a model's proportions are measured against it).
    add("head", BODY, ellipsoid((0, h - 0.115, 0.0), 0.085, 0.115, 0.10))
    # A visor across the eyes shows which way the head faces (+Z).
    add("head", VISOR, box((-0.07, eye_y - 0.02, 0.055), (0.07, eye_y + 0.025, 0.105)))
    for side, s in (("left", 1.0), ("right", -1.0)):
        shoulder, upper_arm, lower_arm, hand = (at(side + n) for n in
                                                ("Shoulder", "UpperArm", "LowerArm", "Hand"))
        add(side + "Shoulder", BODY, capsule(shoulder, upper_arm, 0.045))
        add(side + "UpperArm", JOINT, ellipsoid(upper_arm, 0.058, 0.058, 0.058, 14, 8))
        add(side + "UpperArm", BODY, capsule(upper_arm, lower_arm, 0.047))
        add(side + "LowerArm", JOINT, ellipsoid(lower_arm, 0.045, 0.045, 0.045, 14, 8))
        add(side + "LowerArm", BODY, capsule(lower_arm, hand, 0.038))
        hand_end = hand[0] + s * P["hand_length"] * h * 0.9
        add(side + "Hand", JOINT, box((min(hand[0], hand_end), hand[1] - 0.022, -0.045),
                                      (max(hand[0], hand_end), hand[1] + 0.022, 0.045)))
        upper_leg, lower_leg, foot, toes = (at(side + n) for n in
                                            ("UpperLeg", "LowerLeg", "Foot", "Toes"))
        add(side + "UpperLeg", BODY, capsule(upper_leg, lower_leg, 0.07))
        add(side + "LowerLeg", JOINT, ellipsoid(lower_leg, 0.06, 0.06, 0.06, 14, 8))
        add(side + "LowerLeg", BODY, capsule(lower_leg, foot, 0.052))
        add(side + "Foot", JOINT, ellipsoid(foot, 0.045, 0.045, 0.045, 14, 8))
        x = foot[0]
        add(side + "Foot", BODY, box((x - 0.045, 0.0, -0.05), (x + 0.045, foot[1] + 0.02, toes[2])))
        add(side + "Toes", BODY, box((x - 0.043, 0.0, toes[2]), (x + 0.043, 0.045, toes[2] + 0.06)))
    return out


# ---- glTF / VRM writing ----

MATERIALS = [
    ("body", (0.80, 0.80, 0.78, 1.0), 0.0, 0.6),
    ("joints", (0.34, 0.36, 0.40, 1.0), 0.0, 0.55),
    ("visor", (0.06, 0.07, 0.08, 1.0), 0.3, 0.25),
]


class _Buffer:
    def __init__(self):
        self.data = bytearray()
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def add(self, payload: bytes, target: int | None = None) -> int:
        while len(self.data) % 4:
            self.data.append(0)
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(payload)}
        if target is not None:
            view["target"] = target
        self.data += payload
        self.views.append(view)
        return len(self.views) - 1

    def accessor(self, view: int, component: int, count: int, kind: str, **extra) -> int:
        acc = {"bufferView": view, "componentType": component, "count": count, "type": kind}
        acc.update(extra)
        self.accessors.append(acc)
        return len(self.accessors) - 1


def _f32(x: float) -> float:
    """x rounded to float32, so min/max in the JSON equal the stored values."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def build(version: str) -> bytes:
    """The mannequin as GLB bytes; version '1' writes VRMC_vrm 1.0, '0' the VRM 0.x extension."""
    flip = version == "0"  # VRM 0.x faces -Z: turn the whole body 180 degrees about +Y

    def turn(p):
        return (-p[0], p[1], -p[2]) if flip else tuple(p)

    pos_ms = [turn(p) for p in rest_positions(STATURE_M)]
    buf = _Buffer()
    ARRAY, ELEMENTS, FLOAT, UBYTE, USHORT = 34962, 34963, 5126, 5121, 5123

    primitives = []
    for material in range(len(MATERIALS)):
        positions, normals, joints, indices = [], [], [], []
        for joint, mat, (p, n, idx) in parts(rest_positions(STATURE_M)):
            if mat != material:
                continue
            base = len(positions)
            positions += [turn(v) for v in p]
            normals += [turn(v) for v in n]
            joints += [joint] * len(p)
            indices += [base + i for i in idx]
        assert len(positions) < 65536
        count = len(positions)
        lo = [_f32(min(v[k] for v in positions)) for k in range(3)]
        hi = [_f32(max(v[k] for v in positions)) for k in range(3)]
        pv = buf.add(b"".join(struct.pack("<3f", *v) for v in positions), ARRAY)
        nv = buf.add(b"".join(struct.pack("<3f", *v) for v in normals), ARRAY)
        jv = buf.add(b"".join(struct.pack("<4B", j, 0, 0, 0) for j in joints), ARRAY)
        wv = buf.add(struct.pack("<4B", 255, 0, 0, 0) * count, ARRAY)
        iv = buf.add(struct.pack(f"<{len(indices)}H", *indices), ELEMENTS)
        primitives.append({
            "attributes": {
                "POSITION": buf.accessor(pv, FLOAT, count, "VEC3", min=lo, max=hi),
                "NORMAL": buf.accessor(nv, FLOAT, count, "VEC3"),
                "JOINTS_0": buf.accessor(jv, UBYTE, count, "VEC4"),
                "WEIGHTS_0": buf.accessor(wv, UBYTE, count, "VEC4", normalized=True),
            },
            "indices": buf.accessor(iv, USHORT, len(indices), "SCALAR"),
            "material": material,
        })

    # Rest rotations are identity, so each inverse bind matrix is a translation by -position.
    ibm = b""
    for p in pos_ms:
        ibm += struct.pack("<16f", 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -p[0], -p[1], -p[2], 1)
    ibm_acc = buf.accessor(buf.add(ibm), FLOAT, len(JOINTS), "MAT4")

    nodes = []
    for i, (name, parent) in enumerate(JOINTS):
        local = pos_ms[i] if parent < 0 else _sub(pos_ms[i], pos_ms[parent])
        node = {"name": name, "translation": [round(_f32(c), 6) for c in local]}
        children = [k for k, (_, par) in enumerate(JOINTS) if par == i]
        if children:
            node["children"] = children
        nodes.append(node)
    mesh_node = len(nodes)
    nodes.append({"name": "mannequin", "mesh": 0, "skin": 0})

    gltf = {
        "asset": {"version": "2.0", "generator": "Embody clients/web/tools/make_mannequin.py"},
        "scene": 0,
        "scenes": [{"name": "mannequin", "nodes": [J["hips"], mesh_node]}],
        "nodes": nodes,
        "meshes": [{"name": "mannequin", "primitives": primitives}],
        "skins": [{"name": "humanoid", "joints": list(range(len(JOINTS))),
                   "skeleton": J["hips"], "inverseBindMatrices": ibm_acc}],
        "materials": [{"name": name, "pbrMetallicRoughness": {
            "baseColorFactor": list(color), "metallicFactor": metal, "roughnessFactor": rough}}
            for name, color, metal, rough in MATERIALS],
        "buffers": [{"byteLength": 0}],
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    }
    head_to_eyes = (0.0, round((P["eye_height"] - P["chin_height"]) * STATURE_M, 4),
                    round(P["eye_forward"] * STATURE_M, 4))
    if version == "1":
        gltf["extensionsUsed"] = ["VRMC_vrm"]
        gltf["extensions"] = {"VRMC_vrm": {
            "specVersion": "1.0",
            "meta": {
                "name": "Embody mannequin", "version": "1", "authors": ["Embody"],
                "licenseUrl": "https://vrm.dev/licenses/1.0/",
                "avatarPermission": "everyone", "commercialUsage": "corporation",
                "allowExcessivelyViolentUsage": False, "allowExcessivelySexualUsage": False,
                "allowPoliticalOrReligiousUsage": False, "allowAntisocialOrHateUsage": False,
                "creditNotation": "unnecessary", "allowRedistribution": True,
                "modification": "allowModificationRedistribution",
            },
            "humanoid": {"humanBones": {name: {"node": i} for i, (name, _) in enumerate(JOINTS)}},
            # three-vrm reads the look-at (where the eyes are) only when expressions exist.
            "expressions": {"preset": {}, "custom": {}},
            "lookAt": {"offsetFromHeadBone": list(head_to_eyes), "type": "bone"},
        }}
    else:
        gltf["extensionsUsed"] = ["VRM"]
        gltf["extensions"] = {"VRM": {
            "specVersion": "0.0", "exporterVersion": "Embody make_mannequin.py",
            "meta": {
                "title": "Embody mannequin", "version": "1", "author": "Embody",
                "allowedUserName": "Everyone", "violentUssageName": "Disallow",
                "sexualUssageName": "Disallow", "commercialUssageName": "Allow",
                "licenseName": "CC0",
            },
            "humanoid": {"humanBones": [{"bone": name, "node": i, "useDefaultValues": True}
                                        for i, (name, _) in enumerate(JOINTS)]},
            "firstPerson": {
                "firstPersonBone": J["head"], "firstPersonBoneOffset": {
                    "x": -head_to_eyes[0], "y": head_to_eyes[1], "z": -head_to_eyes[2]},
                "lookAtTypeName": "Bone",
                # The linear curve, the only one three-vrm takes without a warning.
                **{name: {"curve": [0, 0, 0, 1, 1, 1, 1, 0], "xRange": 90, "yRange": 10}
                   for name in ("lookAtHorizontalInner", "lookAtHorizontalOuter",
                                "lookAtVerticalDown", "lookAtVerticalUp")},
            },
            "blendShapeMaster": {"blendShapeGroups": []},
            "materialProperties": [],
        }}
    while len(buf.data) % 4:
        buf.data.append(0)
    gltf["buffers"][0]["byteLength"] = len(buf.data)

    text = json.dumps(gltf, separators=(",", ":"), sort_keys=True).encode()
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(buf.data)
    return (struct.pack("<4sII", b"glTF", 2, total)
            + struct.pack("<I4s", len(text), b"JSON") + text
            + struct.pack("<I4s", len(buf.data), b"BIN\x00") + bytes(buf.data))


def parse_glb(data: bytes) -> tuple[dict, bytes]:
    """The JSON and binary chunks of a GLB; raises ValueError on a malformed container."""
    if len(data) < 20:
        raise ValueError("shorter than a GLB header")
    magic, version, total = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or version != 2 or total != len(data):
        raise ValueError("not a glTF 2.0 binary of the stated length")
    json_len, json_type = struct.unpack_from("<I4s", data, 12)
    if json_type != b"JSON":
        raise ValueError("first chunk is not JSON")
    gltf = json.loads(data[20:20 + json_len])
    rest = 20 + json_len
    bin_len, bin_type = struct.unpack_from("<I4s", data, rest)
    if bin_type != b"BIN\x00":
        raise ValueError("second chunk is not BIN")
    return gltf, data[rest + 8:rest + 8 + bin_len]


def check_rig(data: bytes, version: str) -> list[str]:
    """Problems with a generated file: every joint a VRM human bone on the node of that name, in
    the rest pose of rest_positions, and every vertex bound to an existing joint."""
    problems = []
    gltf, binary = parse_glb(data)
    if version == "1":
        bones = {k: v["node"] for k, v in gltf["extensions"]["VRMC_vrm"]["humanoid"]["humanBones"].items()}
    else:
        bones = {b["bone"]: b["node"] for b in gltf["extensions"]["VRM"]["humanoid"]["humanBones"]}
    sign = -1.0 if version == "0" else 1.0
    expected = rest_positions(STATURE_M)
    world = {}
    for i, (name, parent) in enumerate(JOINTS):
        node = bones.get(name)
        if node is None or gltf["nodes"][node]["name"] != name:
            problems.append(f"{name}: not a human bone on its node")
            continue
        t = gltf["nodes"][node]["translation"]
        world[i] = tuple(t[k] + (world[parent][k] if parent >= 0 else 0.0) for k in range(3))
        want = (sign * expected[i][0], expected[i][1], sign * expected[i][2])
        if math.dist(world[i], want) > 1e-4:
            problems.append(f"{name}: rest position {world[i]} != {want}")
    for prim in gltf["meshes"][0]["primitives"]:
        acc = gltf["accessors"][prim["attributes"]["JOINTS_0"]]
        view = gltf["bufferViews"][acc["bufferView"]]
        chunk = binary[view["byteOffset"]:view["byteOffset"] + view["byteLength"]]
        if max(chunk[0::4]) >= len(JOINTS):
            problems.append("a vertex is bound to a joint the skin does not have")
    return problems


def main() -> int:
    web = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed files")
    ap.add_argument("--out", type=Path, help="write into this folder instead")
    args = ap.parse_args()
    targets = {"1": web / "public/avatars/mannequin.vrm", "0": web / "test/fixtures/mannequin-vrm0.vrm"}
    if args.out:
        targets = {v: args.out / p.name for v, p in targets.items()}
    failed = False
    for version, path in targets.items():
        data = build(version)
        problems = check_rig(data, version)
        for p in problems:
            print(f"{path.name}: {p}", file=sys.stderr)
        failed |= bool(problems)
        if args.check:
            if not path.exists() or path.read_bytes() != data:
                print(f"{path}: differs from what make_mannequin.py builds (run it and commit)",
                      file=sys.stderr)
                failed = True
            else:
                print(f"{path.name}: {len(data)} bytes, matches the generator, rig ok")
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
            print(f"wrote {path} ({len(data)} bytes)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
