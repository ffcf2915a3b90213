"""A PNG file's size, from its header alone, and whether it is whole, checked without decoding it
into pixels: so that a frame that is not a PNG, claims a size far past any render, was cut short
(a worker stopped while writing it) or is damaged is refused before anything loads it. (Blender's
sequencer does not survive a PNG its image library fails on: the process crashes.)

A PNG is an 8-byte signature, then chunks: a 4-byte big-endian length, a 4-byte type, the data
and a CRC-32 of type and data. The first chunk is IHDR (13 bytes: width, height, bit depth,
colour type, compression, filter, interlace); then a palette (PLTE) where the colour type needs
one; the image data, deflated, in consecutive IDAT chunks; the last is IEND, with no data. The
image data inflates to each row's filter byte (0 to 4) and its samples."""
import struct
import zlib
from dataclasses import dataclass

SIGNATURE = b"\x89PNG\r\n\x1a\n"
HEADER_BYTES = len(SIGNATURE) + 8 + 13 + 4  # the signature and the whole IHDR chunk: 33 bytes
MAX_CHUNK_BYTES = 2**31 - 1  # the format's own bound on a chunk's length (and on width and height)
# The bit depths each colour type allows (the format's table), and its samples a pixel.
_BIT_DEPTHS = {0: (1, 2, 4, 8, 16), 2: (8, 16), 3: (1, 2, 4, 8), 4: (8, 16), 6: (8, 16)}
_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}
_CRITICAL = {b"IHDR", b"PLTE", b"IDAT", b"IEND"}  # a reader must stop at any other critical chunk
# Adam7's seven passes: first column, first row, column step, row step.
_ADAM7 = ((0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2))
BLOCK = 2**20  # bytes read, and inflated, at a time: memory stays bounded whatever the frame's size


class PngError(ValueError):
    """The file is not a whole PNG; the message says why, in one line."""


@dataclass(frozen=True)
class PngHeader:
    width: int
    height: int
    bit_depth: int
    colour_type: int
    interlaced: bool = False

    def image_bytes(self):
        """The bytes the image data inflates to: every row's filter byte and samples (of each
        Adam7 pass, when interlaced)."""
        bits = self.bit_depth * _CHANNELS[self.colour_type]
        passes = _ADAM7 if self.interlaced else ((0, 0, 1, 1),)
        total = 0
        for column, row, column_step, row_step in passes:
            width = (self.width - column + column_step - 1) // column_step
            height = (self.height - row + row_step - 1) // row_step
            if width and height:
                total += height * (1 + (width * bits + 7) // 8)
        return total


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
    return PngHeader(width, height, depth, colour, bool(interlace))


def read_header(path):
    """The header of the PNG at ``path``, from its first ``HEADER_BYTES`` bytes only."""
    with open(path, "rb") as handle:
        return parse_header(handle.read(HEADER_BYTES))


def read_whole(path):
    """The header of the PNG at ``path``, after checking that it is whole: its chunks run from
    IHDR to IEND and no further, a reader knows every critical one, their checksums match, the
    palette is there where needed, and the image data is one run of IDAT chunks that inflates
    to exactly the rows its size holds, each with a known filter. Reads and inflates ``BLOCK``
    bytes at a time and keeps none of the pixels: memory stays small for any frame."""
    with open(path, "rb") as handle:
        header = parse_header(handle.read(HEADER_BYTES))
        size = handle.seek(0, 2)
        at, data, palette, previous = HEADER_BYTES, [], False, b"IHDR"
        while True:
            handle.seek(at)
            head = handle.read(8)
            if len(head) < 8:
                raise PngError("a PNG cut short (it ends before its IEND chunk)")
            length, kind = struct.unpack(">I4s", head)
            if length > MAX_CHUNK_BYTES or not kind.isalpha():  # bytes.isalpha: ASCII letters only
                raise PngError(f"a damaged PNG (the chunk at byte {at} is not a chunk)")
            if at + 12 + length > size:
                raise PngError(f"a PNG cut short (its {kind.decode()} chunk runs past the end of the file)")
            if kind[:1].isupper() and kind not in _CRITICAL:
                raise PngError(f"a PNG with a critical chunk no reader knows ({kind.decode()})")
            if kind == b"IHDR":
                raise PngError("a damaged PNG (a second IHDR chunk)")
            if kind == b"IDAT":
                if data and previous != b"IDAT":
                    raise PngError("a damaged PNG (its image data is split by other chunks)")
                data.append((at + 8, length))
            elif kind in (b"PLTE", b"IEND"):
                if length > 768:  # a palette has at most 256 entries of 3 bytes; IEND has none
                    raise PngError(f"a damaged PNG (a {kind.decode()} chunk of {length} bytes)")
                _check_crc(handle, kind, handle.read(length))
                palette |= kind == b"PLTE"
            previous, at = kind, at + 12 + length
            if kind == b"IEND":
                break
        if not data:
            raise PngError("a PNG with no image data (no IDAT chunk)")
        if header.colour_type == 3 and not palette:
            raise PngError("a palette PNG with no palette (no PLTE chunk)")
        if at != size:
            raise PngError(f"a PNG with {size - at} bytes after its IEND chunk")
        _check_image_data(handle, header, data)
    return header


def _check_crc(handle, kind, data, crc=None):
    """The 4 bytes at the handle's position are the CRC-32 of ``kind`` and ``data`` (or ``crc``)."""
    crc = zlib.crc32(data, zlib.crc32(kind)) if crc is None else crc
    if handle.read(4) != struct.pack(">I", crc):
        raise PngError(f"a damaged PNG (its {kind.decode()} chunk's checksum does not match)")


def _check_image_data(handle, header, chunks):
    expected = header.image_bytes()
    # Filter bytes sit every stride bytes only without interlacing (each Adam7 pass has its own).
    stride = None if header.interlaced else expected // header.height
    inflate, made = zlib.decompressobj(), 0

    def take(out):
        nonlocal made
        if stride and out and out[-made % stride::stride].translate(None, b"\0\1\2\3\4"):
            raise PngError("a damaged PNG (a row with a filter no reader knows)")
        made += len(out)
        if made > expected:
            raise PngError(f"a damaged PNG (its image data is more than the {expected:,} bytes its size holds)")

    for start, length in chunks:
        handle.seek(start)
        crc, left = zlib.crc32(b"IDAT"), length
        while left:
            piece = handle.read(min(left, BLOCK))
            if not piece:
                raise PngError("a PNG cut short (while it was read)")
            left -= len(piece)
            crc = zlib.crc32(piece, crc)
            while piece:
                if inflate.eof:
                    raise PngError("a damaged PNG (data after the end of its deflated image)")
                try:
                    take(inflate.decompress(piece, BLOCK))
                except zlib.error:
                    raise PngError("a damaged PNG (its image data does not inflate)") from None
                piece = inflate.unconsumed_tail
        _check_crc(handle, b"IDAT", b"", crc)
    while not inflate.eof:  # what zlib holds back once the input is all in
        out = inflate.decompress(b"", BLOCK)
        if not out:
            raise PngError("a PNG cut short (its deflated image data ends early)")
        take(out)
    if inflate.unused_data:
        raise PngError("a damaged PNG (data after the end of its deflated image)")
    if made != expected:
        raise PngError(f"a damaged PNG (its image data is {made:,} bytes; its size needs {expected:,})")
