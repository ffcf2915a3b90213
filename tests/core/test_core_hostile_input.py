"""Careless or hostile files: one clear error, never a traceback or a machine out of memory."""
import copy
import gzip
import json
import os

import pytest

from kimono_addon.core import limits, obj_io
from kimono_addon.core import manifest as mf

VALID = {
    "format": 1,
    "joints": {"ShoulderRight": {"bone": "RightArm", "threshold": 0.05}},
    "targets": [{"name": "S45", "joint": "ShoulderRight", "rotation": {"quaternion": [1, 0, 0, 0]}, "shape": "s.obj"}],
}


def parse(change):
    data = copy.deepcopy(VALID)
    change(data)
    return mf.parse(json.loads(json.dumps(data)), "m.json")


@pytest.mark.parametrize("change, words", [
    (lambda d: d["targets"][0]["rotation"].update(quaternion=[10**400, 0, 0, 0]), "not finite or is absurdly large"),
    (lambda d: d["targets"][0]["rotation"].update(quaternion=[1e300, 0, 0, 0]), "not finite or is absurdly large"),
    (lambda d: d.update(obj_scale=1e308), "'obj_scale' must be a positive number from"),
    (lambda d: d.update(obj_scale=10**400), "'obj_scale' must be a positive number from"),
    (lambda d: d["joints"]["ShoulderRight"].update(threshold=10**400), "threshold must be a positive number"),
    (lambda d: d["joints"]["ShoulderRight"].update(power=0.001), "power must be a positive number from 0.05"),
    (lambda d: d["targets"][0].update(name="x" * 64), "Blender keeps names of at most 63 bytes"),
    (lambda d: d["targets"][0].update(name="é" * 32), "Blender keeps names of at most 63 bytes"),
    (lambda d: d["joints"]["ShoulderRight"].update(bone="b" * 70), "Blender keeps names of at most 63 bytes"),
    (lambda d: d["joints"]["ShoulderRight"].update(region="r" * 70), "Blender keeps names of at most 63 bytes"),
])
def test_numbers_and_names_beyond_what_the_data_can_hold(change, words):
    with pytest.raises(mf.ManifestError, match=words):
        parse(change)


def test_the_longest_names_blender_keeps_are_accepted():
    manifest = parse(lambda d: d["targets"][0].update(name="x" * 63))
    assert manifest.targets[0].name == "x" * 63


def test_only_regular_files_are_read(tmp_path):
    with pytest.raises(obj_io.ObjError, match="not a regular file"):
        obj_io.read_obj("/dev/zero")
    fifo = tmp_path / "fifo.obj"
    os.mkfifo(fifo)
    with pytest.raises(obj_io.ObjError, match="not a regular file"):
        obj_io.read_obj(str(fifo))  # would wait for a writer forever


def test_a_decompression_bomb_is_refused_without_expanding_it(tmp_path):
    bomb = tmp_path / "bomb.obj.gz"
    with gzip.open(bomb, "wb") as handle:
        for _ in range(64):
            handle.write(b"\n" * 2**20)  # 64 MiB of newlines in a file of about 64 KiB
    assert bomb.stat().st_size < 2**20
    with pytest.raises(obj_io.ObjError, match="larger than 1 MiB once unpacked"):
        obj_io.read_bytes(str(bomb), limit=2**20)
    plain = tmp_path / "big.obj"
    plain.write_bytes(b"v 0 0 0\n" * 200000)
    with pytest.raises(obj_io.ObjError, match="larger than 1 MiB: more than any garment needs"):
        obj_io.read_bytes(str(plain), limit=2**20)
    assert limits.MAX_FILE_BYTES >= 100 * 2**20  # room for a garment of millions of vertices
