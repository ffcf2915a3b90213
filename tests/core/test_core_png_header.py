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


def test_a_png_with_every_row_filter_and_bit_depth_is_read(tmp_path, rng):
    # Rows of random samples, each behind a random one of the five filters: what any writer may make.
    for depth, colour, channels in ((16, 2, 3), (8, 6, 4), (1, 0, 1), (4, 3, 1)):
        width, height = 37, 23
        stride = (width * channels * depth + 7) // 8
        rows = rng.integers(0, 256, (height, 1 + stride), dtype=np.uint8)
        rows[:, 0] = rng.integers(0, 5, height)
        fields = np.array([width, height], dtype=">u4").tobytes() + bytes([depth, colour, 0, 0, 0])
        palette = [chunk(b"PLTE", bytes(3 * 16))] if colour == 3 else []
        half = len(zlib.compress(rows.tobytes())) // 2
        deflated = zlib.compress(rows.tobytes())
        data = (ph.SIGNATURE + chunk(b"IHDR", fields) + b"".join(palette) + chunk(b"IDAT", deflated[:half])
                + chunk(b"IDAT", deflated[half:]) + chunk(b"IEND", b""))  # the data split over two IDATs
        (tmp_path / "f.png").write_bytes(data)
        assert ph.read_whole(tmp_path / "f.png") == ph.PngHeader(width, height, depth, colour)


def test_an_interlaced_png_inflates_to_its_seven_passes(tmp_path):
    # 3x3 grey, 8 bits, Adam7 (counted by hand): passes 1, 4, 5, 6 and 7 hold 1x1, 1x1, 2x1, 1x2
    # and 3x1 pixels, so 2 + 2 + 3 + 2*2 + 4 = 15 bytes with their filter bytes.
    ihdr = chunk(b"IHDR", struct.pack(">IIBBBBB", 3, 3, 8, 0, 0, 0, 1))
    for size, whole in ((15, True), (14, False), (16, False)):
        (tmp_path / "i.png").write_bytes(ph.SIGNATURE + ihdr + chunk(b"IDAT", zlib.compress(bytes(size)))
                                         + chunk(b"IEND", b""))
        if whole:
            assert ph.read_whole(tmp_path / "i.png") == ph.PngHeader(3, 3, 8, 0, True)
        else:
            with pytest.raises(ph.PngError, match="image data is"):
                ph.read_whole(tmp_path / "i.png")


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


HEAD = png(4, 4)[:33]  # the signature and IHDR of a 4x4 RGBA PNG: 4 rows of 1 + 16 bytes
END = chunk(b"IEND", b"")


def idat(data):
    return chunk(b"IDAT", data)


@pytest.mark.parametrize("data, words", [
    (png(4, 4)[:-5], "cut short"),
    (png(4, 4)[:-12], "ends before its IEND"),
    (png(4, 4) + b"tail", "4 bytes after its IEND"),
    (png(4, 4, pixels=False), "no image data"),
    (HEAD + chunk(b"IHDR", png(4, 4)[16:29]) + png(4, 4)[33:], "second IHDR"),
    (HEAD + b"\0\0\0\x01\0\0\0\0" + png(4, 4)[33:], "is not a chunk"),
    (HEAD + chunk(b"ABCD", b"") + png(4, 4)[33:], "critical chunk no reader knows"),
    (HEAD + chunk(b"abCD", b"") + png(4, 4)[33:], None),  # an ancillary chunk a reader may skip
    (HEAD + idat(zlib.compress(bytes(68)))[:-1] + b"\0" + END, "IDAT chunk's checksum"),
    (HEAD + idat(zlib.compress(bytes(68))) + chunk(b"IEND", b"")[:-1] + b"\0", "IEND chunk's checksum"),
    (HEAD + idat(b"\x78\x9c" + b"not deflate at all" * 4) + END, "does not inflate"),
    (HEAD + idat(zlib.compress(bytes(67))) + END, "image data is 67 bytes; its size needs 68"),
    (HEAD + idat(zlib.compress(bytes(69))) + END, "more than the 68 bytes"),
    (HEAD + idat(zlib.compress(bytes(68))[:-6]) + END, "ends early"),
    (HEAD + idat(zlib.compress(bytes(68)) + b"more") + END, "after the end of its deflated image"),
    (HEAD + idat(zlib.compress(bytes(17) + b"\x05" + bytes(50))) + END, "a filter no reader knows"),
    (HEAD + idat(zlib.compress(bytes(68))[:5]) + chunk(b"tEXt", b"k\0v") + idat(zlib.compress(bytes(68))[5:]) + END,
     "split by other chunks"),
    (ph.SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", 4, 4, 8, 3, 0, 0, 0)) + idat(zlib.compress(bytes(20))) + END,
     "no palette"),
    (HEAD + chunk(b"PLTE", bytes(771)) + png(4, 4)[33:], "a PLTE chunk of 771 bytes"),
])
def test_a_png_cut_short_padded_or_damaged_is_refused(tmp_path, data, words):
    path = tmp_path / "bad.png"
    path.write_bytes(data)
    assert ph.read_header(path) == ph.PngHeader(4, 4, 8, ph.read_header(path).colour_type)  # the header is whole
    if words is None:
        assert ph.read_whole(path).width == 4
        return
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


@given(st.dictionaries(st.integers(0, len(png(6, 5)) - 1), st.integers(1, 255), min_size=1, max_size=4))
def test_a_whole_png_with_bytes_changed_is_refused(tmp_path_factory, changes):
    # Every byte is the signature, a length that must add up, or in a checksummed chunk: refused.
    whole = bytearray(png(6, 5))
    for at, change in changes.items():
        whole[at] ^= change
    path = tmp_path_factory.mktemp("changed") / "frame.png"
    path.write_bytes(bytes(whole))
    with pytest.raises(ph.PngError):
        ph.read_whole(path)
