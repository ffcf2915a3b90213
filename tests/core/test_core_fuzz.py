"""Random mutations of a valid delivery against the manifest and OBJ readers: every input is
read or refused with their own error (never another exception), within bounded memory."""
import json
import tracemalloc

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kimono_addon.core import manifest as mf
from kimono_addon.core import obj_io

MANIFEST = json.dumps({
    "format": 1, "obj_up": "Y", "obj_scale": 1.0, "mode": "paper", "fallback": "nearest",
    "joints": {"ShoulderRight": {"bone": "RightArm", "threshold": 0.05, "region": "ShoulderRight", "power": 2},
               "ElbowRight": {"bone": "RightForeArm"}},
    "targets": [{"name": "S45", "joint": "ShoulderRight", "rotation": {"quaternion": [0.92, 0, 0, 0.38]},
                 "shape": "targets/S45.obj.gz", "space": "posed", "pose": {"RightForeArm": {"euler_deg": [0, 0, 45]}}},
                {"name": "E90", "joint": "ElbowRight", "rotation": {"euler_deg": [0, 0, 90], "order": "XZY"},
                 "shape": {"object": "E90"}, "space": "rest"}]}).encode()
OBJ = (b"# garment\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
       b"f 1/1/1 2/1/1 3/1/1\nf 1//1 3//1 4//1\nf -4 -2 -1\n")
MEMORY_BOUND = 64 * 2**20  # bytes: far above what reading a few hundred bytes needs

mutation = st.lists(st.tuples(st.sampled_from(["flip", "insert", "delete", "cut", "repeat"]),
                              st.integers(0, 10**6), st.binary(min_size=1, max_size=8)), min_size=1, max_size=6)


def mutate(data, steps):
    data = bytearray(data)
    for kind, where, blob in steps:
        at = where % (len(data) + 1)
        if kind == "flip" and data:
            data[at % len(data)] ^= blob[0] or 1
        elif kind == "insert":
            data[at:at] = blob
        elif kind == "delete":
            del data[at:at + len(blob)]
        elif kind == "cut":
            del data[at:]
        elif kind == "repeat":
            data[at:at] = bytes(data[at:at + 16]) * (1 + blob[0] % 32)
    return bytes(data)


def bounded(read):
    tracemalloc.start()
    try:
        read()
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert peak < MEMORY_BOUND, f"reading took {peak / 2**20:.1f} MiB"


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(mutation)
def test_mutated_manifests_are_read_or_refused_with_a_manifest_error(steps):
    data = mutate(MANIFEST, steps)

    def read():
        try:
            parsed = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            return  # not JSON: load() says so as a ManifestError (tested in test_core_manifest)
        try:
            mf.parse(parsed, "m.json")
        except mf.ManifestError:
            pass

    bounded(read)


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(mutation)
def test_mutated_objs_are_read_or_refused_with_an_obj_error(steps):
    data = mutate(OBJ, steps)

    def read():
        try:
            mesh = obj_io.parse_obj(data, "g.obj")
        except obj_io.ObjError:
            return
        assert mesh.positions.shape[1] == 3 and len(mesh.face_vertices) == int(mesh.face_sizes.sum())
        assert mesh.face_vertices.min(initial=0) >= 0 and mesh.face_vertices.max(initial=0) < len(mesh.positions)

    bounded(read)


@pytest.mark.parametrize("path", ["m.json"])
def test_load_reports_text_that_is_not_json(tmp_path, path):
    (tmp_path / path).write_bytes(MANIFEST[:40])
    with pytest.raises(mf.ManifestError):
        mf.load(str(tmp_path / path))
