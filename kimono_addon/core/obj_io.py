"""Vertex positions and face topology from Wavefront OBJ files (plain or gzipped), with numpy.

Marvelous Designer, CLO and Blender write one ``v x y z`` line per vertex; the parsing here is
done on the file's bytes by numpy in C, never a Python loop over lines.
"""
import gzip
import io
import os
import stat
import zlib
from dataclasses import dataclass

import numpy as np

from . import limits

# ASCII whitespace as ``bytes.split`` sees it.
_WHITESPACE = np.zeros(256, dtype=bool)
_WHITESPACE[[9, 10, 11, 12, 13, 32]] = True
# What a face line may hold once its texture and normal indices are cut out.
_FACE_CHARACTERS = _WHITESPACE.copy()
_FACE_CHARACTERS[[ord(c) for c in "0123456789+-"]] = True


class ObjError(ValueError):
    pass


@dataclass(frozen=True)
class ObjMesh:
    positions: np.ndarray  # (V, 3) float64, as written in the file
    face_sizes: np.ndarray  # (F,) corners per face; empty when the file has no faces
    face_vertices: np.ndarray  # (sum of face_sizes,) 0-based vertex index per corner


def read_bytes(path, limit=limits.MAX_FILE_BYTES):
    """The file's bytes, gunzipped when it is gzip, at most ``limit`` of them: a file that is
    larger, or expands to more (a decompression bomb), is refused before it fills the memory.
    Only regular files are read (not a device like /dev/zero, not a FIFO that never ends)."""
    if not stat.S_ISREG(os.stat(path).st_mode):
        raise ObjError(f"{path}: not a regular file")
    with open(path, "rb") as handle:
        packed = handle.read(2) == b"\x1f\x8b"  # gzip magic, whatever the file is called
        handle.seek(0)
        if not packed:
            data = handle.read(limit + 1)
        else:
            try:
                with gzip.GzipFile(fileobj=handle) as unpacked:
                    data = unpacked.read(limit + 1)  # streamed: never more than the limit in memory
            except (OSError, EOFError, zlib.error) as error:
                raise ObjError(f"{path}: not a readable gzip file ({error})") from None
    if len(data) > limit:
        raise ObjError(f"{path}: larger than {limit // 2**20} MiB{' once unpacked' if packed else ''}: "
                       "more than any garment needs")
    return data


def _lines(data):
    """The file as a byte array (ending in a newline) with every line's start, length and kind."""
    buf = np.frombuffer(bytes(data) + b"\n", dtype=np.uint8)
    ends = np.flatnonzero(buf == 10)
    starts = np.concatenate([[0], ends[:-1] + 1])
    first = buf[starts]
    second = buf[np.minimum(starts + 1, len(buf) - 1)]
    keyword_ends = (second == 32) | (second == 9)
    return buf, starts, ends - starts + 1, keyword_ends & (first == ord("v")), keyword_ends & (first == ord("f"))


def _select(buf, starts, lengths, chosen):
    """The bytes of the chosen lines, concatenated (each keeps its newline), and their starts in it."""
    selected = buf[np.repeat(chosen, lengths)]
    line_starts = np.concatenate([[0], np.cumsum(lengths[chosen])[:-1]]).astype(np.int64)
    return selected, line_starts


def _tokens_per_line(selected, line_count):
    """Whitespace-separated tokens on each of the newline-terminated lines in ``selected``."""
    space = _WHITESPACE[selected]
    token_starts = np.flatnonzero(~space & np.concatenate([[True], space[:-1]]))
    newlines = np.flatnonzero(selected == 10)
    return np.bincount(np.searchsorted(newlines, token_starts), minlength=line_count)[:line_count]


def parse_obj(data, source="<obj>"):
    lines = _lines(data)
    buf, starts, lengths, is_vertex, is_face = lines
    vertex_count = int(np.count_nonzero(is_vertex))
    if not vertex_count:
        raise ObjError(f"{source}: no vertex ('v x y z') lines")
    if vertex_count > limits.MAX_VERTICES:
        raise ObjError(f"{source}: {vertex_count:,} vertices; at most {limits.MAX_VERTICES:,}")
    selected, line_starts = _select(buf, starts, lengths, is_vertex)
    selected[line_starts] = 32  # the 'v' keyword
    per_line = _tokens_per_line(selected, vertex_count)
    counts = np.unique(per_line)
    if len(counts) != 1 or counts[0] not in (3, 4, 6, 7):
        usual = int(np.bincount(per_line).argmax())
        odd = int(np.flatnonzero(per_line != usual)[0]) if len(counts) > 1 else 0
        line = int(np.flatnonzero(is_vertex)[odd]) + 1
        raise ObjError(f"{source}: vertex lines must all have 3 coordinates (optionally w or a colour), "
                       f"line {line} has {int(per_line[odd])} numbers"
                       + (f" where the others have {usual}" if len(counts) > 1 else ""))
    try:
        numbers = np.array(selected.tobytes().split(), dtype=float).reshape(vertex_count, int(counts[0]))
    except ValueError as error:
        raise ObjError(f"{source}: a vertex line is not numeric ({error})") from None
    positions = numbers[:, :3]
    if not np.all(np.isfinite(positions)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(positions), axis=1))[0])
        raise ObjError(f"{source}: vertex {bad + 1} is not finite: {positions[bad].tolist()}")
    face_sizes, face_vertices = _faces(lines, len(positions), source)
    return ObjMesh(positions, face_sizes, face_vertices)


def _parse_faces(data, vertex_count, source):
    return _faces(_lines(data), vertex_count, source)


def _faces(lines, vertex_count, source):
    buf, starts, lengths, is_vertex, is_face = lines
    face_count = int(np.count_nonzero(is_face))
    if not face_count:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    selected, line_starts = _select(buf, starts, lengths, is_face)
    # "f 1/1/1 2/2/2 3/3/3" -> "0 1 2 3": the keyword becomes a 0 (never a valid OBJ index) that
    # separates the faces, and everything from a corner's first '/' to the next blank (its texture
    # and normal indices) is cut out.
    selected[line_starts] = ord("0")
    slashes = np.flatnonzero(selected == ord("/"))
    if slashes.size:
        blanks = np.flatnonzero(_WHITESPACE[selected])  # the line's newline always follows
        next_blank = np.searchsorted(blanks, slashes)
        first = np.concatenate([[True], next_blank[1:] != next_blank[:-1]])  # a corner's first '/'
        edges = np.empty(2 * int(np.count_nonzero(first)), dtype=np.int64)
        edges[0::2] = slashes[first]
        edges[1::2] = blanks[next_blank[first]]
        runs = np.diff(np.concatenate([[0], edges, [len(selected)]]))
        selected = selected[np.repeat(np.arange(len(runs)) % 2 == 0, runs)]
    allowed = _FACE_CHARACTERS[selected]
    if not np.all(allowed):
        bad = selected[int(np.flatnonzero(~allowed)[0])]
        raise ObjError(f"{source}: a face line is not made of vertex indices (found {bytes([bad])!r})")
    # Whitespace-split tokens cast by numpy (in C); a sign inside a number ("1-2"), a lone sign or
    # an index past int64 is not an index.
    try:
        tokens = np.array(selected.tobytes().split()).astype(np.int64)
    except (ValueError, OverflowError):
        raise ObjError(f"{source}: a face line is not made of vertex indices") from None
    breaks = np.flatnonzero(tokens == 0)
    if len(breaks) != face_count:
        raise ObjError(f"{source}: a face uses vertex index 0; OBJ indices start at 1 (or count back from -1)")
    face_sizes = np.diff(np.concatenate([breaks, [len(tokens)]])) - 1
    corners = tokens[tokens != 0]
    # Negative indices count back from the vertices read so far (before that face's line).
    vertices_before = np.cumsum(is_vertex)[is_face]
    before = np.repeat(vertices_before, face_sizes)
    resolved = np.where(corners < 0, before + corners, corners - 1)
    bad = (resolved < 0) | (resolved >= vertex_count)
    if np.any(bad):
        first = int(np.flatnonzero(bad)[0])
        raise ObjError(f"{source}: a face uses vertex {int(corners[first])} but the file has {vertex_count} vertices"
                       + (f" ({int(before[first])} before that face)" if corners[first] < 0 else ""))
    return face_sizes, resolved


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


def format_obj(positions, face_sizes=None, face_vertices=None, decimals=6):
    """OBJ text (bytes) of ``positions`` (V, 3), ``decimals`` places (6: a micrometre in metres),
    and faces (0-based corners) when given: what ``parse_obj`` reads back. Formatted by numpy,
    no Python loop over vertices."""
    positions = np.asarray(positions, dtype=float)
    if positions.ndim != 2 or positions.shape[1] != 3 or not np.all(np.isfinite(positions)):
        raise ObjError("positions must be finite (V, 3) numbers")
    buffer = io.StringIO()
    np.savetxt(buffer, positions, fmt=f"v %.{decimals}f %.{decimals}f %.{decimals}f")
    text = buffer.getvalue()
    if face_sizes is not None and len(face_sizes):
        sizes = np.asarray(face_sizes, dtype=np.int64)
        corners = (np.asarray(face_vertices, dtype=np.int64) + 1).astype(str)
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        # One "f a b c" line per face: the corners joined, split where each face ends.
        words = np.char.add(corners, " ")
        ends = starts + sizes - 1
        words[ends] = np.char.add(corners[ends], "\n")
        heads = np.full(len(corners), "", dtype=object)
        heads[starts] = "f "
        text += "".join(np.char.add(heads.astype(str), words).tolist())
    return text.encode("ascii")
