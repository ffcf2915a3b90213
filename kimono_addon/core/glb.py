"""Reading a binary glTF (.glb) back: its JSON and the numbers of an accessor. Enough to check
what Blender's exporter wrote (morph target names, vertex counts, sampled weights); pure numpy.
"""
import json
import struct

import numpy as np

from . import limits

_COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


class GlbError(ValueError):
    pass


def read(path):
    """``(document, binary)``: the glTF JSON of a .glb file and its binary chunk (bytes)."""
    with open(path, "rb") as handle:
        data = handle.read(limits.MAX_FILE_BYTES + 1)
    if len(data) > limits.MAX_FILE_BYTES:
        raise GlbError(f"{path}: larger than {limits.MAX_FILE_BYTES // 2**20} MiB")
    if len(data) < 20 or data[:4] != b"glTF":
        raise GlbError(f"{path}: not a binary glTF file")
    version, length = struct.unpack_from("<II", data, 4)
    if version != 2 or length > len(data):
        raise GlbError(f"{path}: glTF version {version}, length {length}: not a whole glTF 2 file")
    document, binary, offset = None, b"", 12
    while offset + 8 <= length:
        size, kind = struct.unpack_from("<II", data, offset)
        chunk = data[offset + 8:offset + 8 + size]
        if kind == 0x4E4F534A:  # JSON
            document = json.loads(chunk.decode("utf-8"))
        elif kind == 0x004E4942:  # BIN
            binary = chunk
        offset += 8 + size
    if document is None:
        raise GlbError(f"{path}: no JSON chunk")
    return document, binary


def accessor(document, binary, index):
    """The values of accessor ``index``: (count,) or (count, components), as floats (normalised
    integers are not scaled: morph weights and times are floats)."""
    spec = document["accessors"][index]
    dtype = np.dtype(_COMPONENTS[spec["componentType"]])
    width = _SIZES[spec["type"]]
    count = spec["count"]
    if "bufferView" not in spec:
        return np.zeros((count, width) if width > 1 else count)
    view = document["bufferViews"][spec["bufferView"]]
    start = view.get("byteOffset", 0) + spec.get("byteOffset", 0)
    stride = view.get("byteStride", dtype.itemsize * width)
    rows = np.ndarray((count, width), dtype=dtype, buffer=binary, offset=start, strides=(stride, dtype.itemsize))
    values = rows.astype(float)
    return values[:, 0] if width == 1 else values
