"""Vertex positions and face topology from Wavefront OBJ files (plain or gzipped), with numpy.

Marvelous Designer, CLO and Blender write one ``v x y z`` line per vertex; the parsing here is
done by the regex engine and numpy in C, never a Python loop over lines.
"""
import gzip
import re
from dataclasses import dataclass

import numpy as np

_VERTEX_LINE = re.compile(rb"^v[ \t]+([^\r\n]*)", re.MULTILINE)
_FACE_LINE = re.compile(rb"^f[ \t]+([^\r\n]*)", re.MULTILINE)
_FACE_SUFFIX = re.compile(rb"/[^\s]*")


class ObjError(ValueError):
    pass


@dataclass(frozen=True)
class ObjMesh:
    positions: np.ndarray  # (V, 3) float64, as written in the file
    face_sizes: np.ndarray  # (F,) corners per face; empty when the file has no faces
    face_vertices: np.ndarray  # (sum of face_sizes,) 0-based vertex index per corner


def read_bytes(path):
    with open(path, "rb") as handle:
        data = handle.read()
    if data[:2] == b"\x1f\x8b":  # gzip magic, whatever the file is called
        try:
            data = gzip.decompress(data)
        except (OSError, EOFError) as error:
            raise ObjError(f"{path}: not a readable gzip file ({error})") from None
    return data


def parse_obj(data, source="<obj>"):
    vertex_lines = _VERTEX_LINE.findall(data)
    if not vertex_lines:
        raise ObjError(f"{source}: no vertex ('v x y z') lines")
    values = np.array(b" ".join(vertex_lines).split(), dtype=object)
    per_line = len(values) / len(vertex_lines)
    if per_line not in (3.0, 4.0, 6.0, 7.0):
        raise ObjError(f"{source}: vertex lines must have 3 coordinates (optionally w or a colour), "
                       f"found {len(values)} numbers on {len(vertex_lines)} lines")
    try:
        numbers = values.astype(float).reshape(len(vertex_lines), int(per_line))
    except ValueError as error:
        raise ObjError(f"{source}: a vertex line is not numeric ({error})") from None
    positions = numbers[:, :3]
    if not np.all(np.isfinite(positions)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(positions), axis=1))[0])
        raise ObjError(f"{source}: vertex {bad + 1} is not finite: {positions[bad].tolist()}")
    face_sizes, face_vertices = _parse_faces(data, len(positions), source)
    return ObjMesh(positions, face_sizes, face_vertices)


def _parse_faces(data, vertex_count, source):
    face_lines = _FACE_LINE.findall(data)
    if not face_lines:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    # "f 1/1/1 2/2/2 3/3/3" -> "1 2 3"; faces are separated by a 0, never a valid OBJ index.
    joined = _FACE_SUFFIX.sub(b"", b" 0 ".join(face_lines))
    try:
        tokens = np.array(joined.split(), dtype=np.int64)
    except ValueError as error:
        raise ObjError(f"{source}: a face line is not made of vertex indices ({error})") from None
    breaks = np.flatnonzero(tokens == 0)
    face_sizes = np.diff(np.concatenate([[-1], breaks, [len(tokens)]])) - 1
    corners = tokens[tokens != 0]
    # Negative indices count back from the vertices read so far; resolve them against the end.
    corners = np.where(corners < 0, vertex_count + corners, corners - 1)
    if corners.size and (corners.min() < 0 or corners.max() >= vertex_count):
        raise ObjError(f"{source}: a face uses vertex {int(corners.max()) + 1} but the file has {vertex_count}")
    return face_sizes, corners


def read_obj(path):
    try:
        data = read_bytes(path)
    except FileNotFoundError:
        raise ObjError(f"{path}: file not found") from None
    except OSError as error:
        raise ObjError(f"{path}: cannot be read ({error.strerror})") from None
    return parse_obj(data, str(path))


def to_blender_axes(positions, up="Y", scale=1.0):
    """OBJ coordinates to Blender's Z-up object space, as Blender's OBJ importer maps them by
    default (up Y, forward -Z: ``(x, y, z) -> (x, -z, y)``)."""
    positions = np.asarray(positions, dtype=float) * scale
    if up == "Z":
        return positions.copy()
    if up == "Y":
        return np.stack([positions[:, 0], -positions[:, 2], positions[:, 1]], axis=1)
    raise ObjError(f"obj_up must be 'Y' or 'Z', not {up!r}")
