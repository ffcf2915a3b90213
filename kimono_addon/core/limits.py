"""The limits input is checked against before anything large is read or allocated, so that a
careless or hostile file is one clear error instead of a crash or a machine out of memory.
Documented in the manual (docs/manifest.md, "Limits")."""
import json
import os
import re
import stat

import numpy as np

MAX_NAME_BYTES = 63  # Blender keeps at most 63 bytes of a name; a longer one would be cut
MAX_FILE_BYTES = 256 * 2**20  # an OBJ or weights file, after decompression: 256 MiB (about 4 million vertices)
MAX_VERTICES = 4_000_000  # vertices of one garment or shape: far beyond any garment, within memory
MAX_COORDINATE = 1e5  # metres from the object's origin, after obj_scale: beyond it single precision loses millimetres
OBJ_SCALE_RANGE = (1e-6, 1e6)
TWIST_WEIGHT_RANGE = (0.0, 100.0)  # distance swing_twist's weight of the twist
POWER_RANGE = (0.05, 100.0)  # mode fitted's Shepard power, as the garment's setting allows it
MAX_THRESHOLD = 1e6
MAX_JSON_DEPTH = 32  # objects and lists inside one another in a manifest or bone map (they need 6 and 2)
# Rendering on a farm (farm-prepare, assemble; docs/farm.md, "Limits").
RESOLUTION_RANGE = (4, 16384)  # pixels a side: Blender's least; 16K, past any delivery, before memory runs out
SAMPLES_RANGE = (1, 65536)  # samples per pixel: 64K is far past any production render; more is a typo
FARM_FRAME_RANGE = (0, 1_048_574)  # the frame numbers a scene's range takes in Blender (it clamps others to them)


def read_text(path, error, what="file"):
    """A text file's contents: a regular file of at most ``MAX_FILE_BYTES``, no NUL byte, UTF-8
    (a BOM allowed). Anything else raises ``error`` (an exception class) with one line."""
    if not stat.S_ISREG(os.stat(path).st_mode):
        raise error(f"{path}: not a regular file")
    if os.path.getsize(path) > MAX_FILE_BYTES:
        raise error(f"{path}: larger than {MAX_FILE_BYTES // 2**20} MiB: more than any {what} needs")
    with open(path, "rb") as handle:
        data = handle.read(MAX_FILE_BYTES + 1)
    if b"\0" in data:
        raise error(f"{path}: not a {what} (it is binary)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise error(f"{path}: not a {what} in UTF-8 text") from None


def name_error(name, what):
    """A message when ``name`` is not a name Blender keeps whole, else None."""
    try:
        size = len(name.encode("utf-8"))
    except UnicodeEncodeError:  # a lone surrogate, as JSON's "\ud800" gives: not text Blender can hold
        return f"{what} {name[:40]!r} is not valid text (it has a lone surrogate)"
    if size > MAX_NAME_BYTES:
        return f"{what} {name[:40]!r}... is {size} bytes long: Blender keeps names of at most {MAX_NAME_BYTES} bytes"
    return None


# A string, or an unclosed one to the end of the text (the parser stops there): never a second
# try from a later quote, so a text of unclosed strings is scanned once, not once per quote.
_JSON_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"?', re.DOTALL)
_NOT_BRACKET = re.compile(r"[^\[\]{}]+")


def json_depth(text):
    """How deeply a JSON text's objects and lists nest, counted without parsing it (brackets in
    strings do not count), so that a file nested too deeply for Python's parser is refused before
    it is parsed. Linear in the text, bounded memory."""
    brackets = np.frombuffer(_NOT_BRACKET.sub("", _JSON_STRING.sub("", text)).encode("ascii"), dtype=np.uint8)
    if not brackets.size:
        return 0
    steps = np.where((brackets == ord("[")) | (brackets == ord("{")), 1, -1)
    return int(np.cumsum(steps).max())


def load_json(text, error, where, what):
    """The JSON ``text`` of a ``what`` (a manifest, a bone map) at ``where``, read strictly:
    nesting bounded before the parser sees it (which would end in a ``RecursionError``), a key
    twice in one object refused (``json`` would keep the last silently), and every failure one
    line as ``error`` (an exception class)."""
    depth = json_depth(text)
    if depth > MAX_JSON_DEPTH:
        raise error(f"{where}: nested {depth} deep, more than any {what} (at most {MAX_JSON_DEPTH})")

    def no_duplicate_keys(pairs):
        seen = set()
        for key, _ in pairs:
            if key in seen:
                shown = repr(key) if len(repr(key)) <= 60 else repr(key)[:60] + "..."
                raise error(f"{where}: {shown} appears twice in the same JSON object")
            seen.add(key)
        return dict(pairs)

    try:
        return json.loads(text, object_pairs_hook=no_duplicate_keys)
    except error:
        raise
    except json.JSONDecodeError as problem:
        raise error(f"{where}: not valid JSON: {problem.msg} at line {problem.lineno}, column {problem.colno}") from None
    except ValueError as problem:  # an integer of more digits than Python converts
        raise error(f"{where}: not a {what} ({str(problem).split(';')[0]})") from None
    except RecursionError:  # past the parser's own limit, should the scan ever count less
        raise error(f"{where}: nested too deeply to be a {what}") from None

