"""The PNG header reader: a PNG's size from its header alone, and a file refused when it is not a
PNG, claims an impossible header, or is cut short or padded; any other bytes are refused with
its own error, never another exception."""
import struct
import zlib

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kimono_addon.core import png_header as ph


def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png(width, height, depth=8, colour=6, claimed=None, pixels=True):
    """A whole PNG of ``width`` x ``height`` (its header may claim another size: ``claimed``)."""
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[colour]
    row = bytes(1 + (width * channels * depth + 7) // 8)  # a filter byte, then the row's samples
    cw, ch = claimed or (width, height)
    ihdr = struct.pack(">IIBBBBB", cw, ch, depth, colour, 0, 0, 0)
    body = [chunk(b"PLTE", bytes(3))] if colour == 3 else []
    if pixels:
        body.append(chunk(b"IDAT", zlib.compress(row * height)))
    return ph.SIGNATURE + chunk(b"IHDR", ihdr) + b"".join(body) + chunk(b"IEND", b"")


def test_the_size_comes_from_the_header(tmp_path):
    path = tmp_path / "frame.png"
    path.write_bytes(png(7, 5))
    assert ph.read_header(path) == ph.PngHeader(7, 5, 8, 6)
    assert ph.read_whole(path) == ph.PngHeader(7, 5, 8, 6)


def test_a_png_numpy_and_zlib_write_is_read(tmp_path):
    # A header whose fields come from elsewhere than this file's own helper: numpy's big-endian ints.
    fields = np.array([1920, 1080], dtype=">u4").tobytes() + bytes([16, 2, 0, 0, 0])
    data = ph.SIGNATURE + chunk(b"IHDR", fields) + chunk(b"IDAT", zlib.compress(b"\0")) + chunk(b"IEND", b"")
    (tmp_path / "f.png").write_bytes(data)
    assert ph.read_whole(tmp_path / "f.png") == ph.PngHeader(1920, 1080, 16, 2)


def test_a_huge_claim_is_read_without_reading_pixels(tmp_path):
    # 30000 x 30000 claimed by a file of a few dozen bytes: the size is known, nothing allocated.
    path = tmp_path / "claim.png"
    path.write_bytes(png(1, 1, claimed=(30000, 30000)))
    assert path.stat().st_size < 100
    assert (ph.read_header(path).width, ph.read_header(path).height) == (30000, 30000)


@pytest.mark.parametrize("data, words", [
    (b"", "not a PNG"),
    (b"GIF89a" + bytes(40), "not a PNG"),
    (b"\xff\xd8\xff\xe0" + bytes(40), "not a PNG"),
    (ph.SIGNATURE + b"\0\0", "cut short in its header"),
    (ph.SIGNATURE + chunk(b"IDAT", bytes(13)), "first chunk is not a 13-byte IHDR"),
    (ph.SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", 0, 5, 8, 6, 0, 0, 0)), "impossible size 0x5"),
    (ph.SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", 2**31, 5, 8, 6, 0, 0, 0)), "impossible size"),
    (ph.SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", 5, 5, 7, 6, 0, 0, 0)), "impossible header"),
    (ph.SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", 5, 5, 8, 5, 0, 0, 0)), "impossible header"),
    (ph.SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", 5, 5, 8, 6, 0, 0, 2)), "impossible header"),
    (png(3, 3)[:29] + b"\0\0\0\0", "checksum does not match"),
])
def test_what_is_not_a_png_header_is_refused(tmp_path, data, words):
    path = tmp_path / "bad.png"
    path.write_bytes(data)
    with pytest.raises(ph.PngError, match=words):
        ph.read_header(path)


@pytest.mark.parametrize("data, words", [
    (png(4, 4)[:-5], "cut short"),
    (png(4, 4)[:-12], "ends before its IEND"),
    (png(4, 4) + b"tail", "4 bytes after its IEND"),
    (png(4, 4, pixels=False), "no image data"),
    (png(4, 4)[:33] + chunk(b"IHDR", png(4, 4)[16:29]) + png(4, 4)[33:], "second IHDR"),
    (png(4, 4)[:33] + b"\0\0\0\x01\0\0\0\0" + png(4, 4)[33:], "is not a chunk"),
])
def test_a_png_cut_short_or_padded_is_refused(tmp_path, data, words):
    path = tmp_path / "bad.png"
    path.write_bytes(data)
    ph.read_header(path)  # the header alone is whole
    with pytest.raises(ph.PngError, match=words):
        ph.read_whole(path)


headers = st.tuples(st.integers(1, 2**31 - 1), st.integers(1, 2**31 - 1),
                    st.sampled_from([(d, c) for c, depths in ph._BIT_DEPTHS.items() for d in depths]))


@given(headers)
def test_every_valid_header_reads_back(header):
    width, height, (depth, colour) = header
    data = ph.SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0))
    assert ph.parse_header(data) == ph.PngHeader(width, height, depth, colour)


@given(headers, st.integers(0, ph.HEADER_BYTES - 1), st.integers(1, 255))
def test_any_changed_header_byte_is_refused(header, at, change):
    # CRC-32 finds every change inside one byte, and the signature, length and type are compared
    # outright: so no changed byte of the 33 passes as another valid header.
    width, height, (depth, colour) = header
    data = bytearray(ph.SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0)))
    data[at] ^= change
    with pytest.raises(ph.PngError):
        ph.parse_header(bytes(data))


@given(st.integers(2, 9), st.integers(2, 9), st.data())
def test_every_cut_of_a_whole_png_is_refused(tmp_path_factory, width, height, data):
    whole = png(width, height)
    cut = data.draw(st.integers(0, len(whole) - 1))
    path = tmp_path_factory.mktemp("cut") / "frame.png"
    path.write_bytes(whole[:cut])
    with pytest.raises(ph.PngError):
        ph.read_whole(path)


@given(st.binary(max_size=200))
def test_any_bytes_are_read_or_refused_with_its_own_error(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("any") / "frame.png"
    for blob in (data, ph.SIGNATURE + data, png(2, 2)[:33] + data):
        path.write_bytes(blob)
        try:
            ph.read_whole(path)
        except ph.PngError as error:
            assert "\n" not in str(error)
