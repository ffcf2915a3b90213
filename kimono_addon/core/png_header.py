"""A PNG file's size and completeness, read from its chunk headers without decoding a pixel, so
that a frame that is not a PNG, claims a size far past any render, or was cut short (a worker
stopped while writing it) is refused before anything loads it.

A PNG is an 8-byte signature, then chunks: a 4-byte big-endian length, a 4-byte type, the data
and a CRC-32 of type and data. The first chunk is IHDR (13 bytes: width, height, bit depth,
colour type, compression, filter, interlace); the last is IEND, with no data."""
import struct
import zlib
from dataclasses import dataclass

SIGNATURE = b"\x89PNG\r\n\x1a\n"
HEADER_BYTES = len(SIGNATURE) + 8 + 13 + 4  # the signature and the whole IHDR chunk: 33 bytes
MAX_CHUNK_BYTES = 2**31 - 1  # the format's own bound on a chunk's length (and on width and height)
# The bit depths each colour type allows (the format's table).
_BIT_DEPTHS = {0: (1, 2, 4, 8, 16), 2: (8, 16), 3: (1, 2, 4, 8), 4: (8, 16), 6: (8, 16)}


class PngError(ValueError):
    """The file is not a whole PNG; the message says why, in one line."""


@dataclass(frozen=True)
class PngHeader:
    width: int
    height: int
    bit_depth: int
    colour_type: int


def parse_header(data):
    """The header of a PNG whose first bytes are ``data`` (at least ``HEADER_BYTES`` of them):
    signature, IHDR and its CRC checked. Raises ``PngError``."""
    data = bytes(data[:HEADER_BYTES])
    if data[:len(SIGNATURE)] != SIGNATURE:
        raise PngError("not a PNG (its first bytes are not a PNG's signature)")
    if len(data) < HEADER_BYTES:
        raise PngError("a PNG cut short in its header")
    length, kind = struct.unpack(">I4s", data[8:16])
    if kind != b"IHDR" or length != 13:
        raise PngError("not a PNG (its first chunk is not a 13-byte IHDR)")
    body, (crc,) = data[16:29], struct.unpack(">I", data[29:33])
    if zlib.crc32(kind + body) != crc:
        raise PngError("a damaged PNG (its header's checksum does not match)")
    width, height, depth, colour, compression, filtering, interlace = struct.unpack(">IIBBBBB", body)
    if not (0 < width <= MAX_CHUNK_BYTES and 0 < height <= MAX_CHUNK_BYTES):
        raise PngError(f"a PNG with an impossible size {width}x{height}")
    if depth not in _BIT_DEPTHS.get(colour, ()) or compression or filtering or interlace > 1:
        raise PngError(f"a PNG with an impossible header (bit depth {depth}, colour type {colour})")
    return PngHeader(width, height, depth, colour)


def read_header(path):
    """The header of the PNG at ``path``, from its first ``HEADER_BYTES`` bytes only."""
    with open(path, "rb") as handle:
        return parse_header(handle.read(HEADER_BYTES))


def read_whole(path):
    """The header of the PNG at ``path``, after checking that its chunks run whole from IHDR to
    IEND, with image data (IDAT) among them and nothing after: a file cut short or padded is
    refused. Reads only the 8 bytes before each chunk's data (it seeks over the data), so a
    large frame costs one small read per chunk."""
    with open(path, "rb") as handle:
        header = parse_header(handle.read(HEADER_BYTES))
        size = handle.seek(0, 2)
        at, seen_data = HEADER_BYTES, False
        while True:
            handle.seek(at)
            head = handle.read(8)
            if len(head) < 8:
                raise PngError("a PNG cut short (it ends before its IEND chunk)")
            length, kind = struct.unpack(">I4s", head)
            if length > MAX_CHUNK_BYTES or not kind.isalpha():  # bytes.isalpha: ASCII letters only
                raise PngError(f"a damaged PNG (a chunk at byte {at} is not a chunk)")
            at += 12 + length
            if at > size:
                raise PngError(f"a PNG cut short (its {kind.decode()} chunk runs past the end of the file)")
            if kind == b"IHDR":
                raise PngError("a damaged PNG (a second IHDR chunk)")
            seen_data |= kind == b"IDAT"
            if kind == b"IEND":
                break
        if not seen_data:
            raise PngError("a PNG with no image data (no IDAT chunk)")
        if at != size:
            raise PngError(f"a PNG with {size - at} bytes after its IEND chunk")
    return header
