"""The limits input is checked against before anything large is read or allocated, so that a
careless or hostile file is one clear error instead of a crash or a machine out of memory.
Documented in the manual (docs/manifest.md, "Limits")."""
import os
import stat

MAX_NAME_BYTES = 63  # Blender keeps at most 63 bytes of a name; a longer one would be cut
MAX_FILE_BYTES = 256 * 2**20  # an OBJ or weights file, after decompression: 256 MiB (about 4 million vertices)
MAX_VERTICES = 4_000_000  # vertices of one garment or shape: far beyond any garment, within memory
MAX_COORDINATE = 1e5  # metres from the object's origin, after obj_scale: beyond it single precision loses millimetres
OBJ_SCALE_RANGE = (1e-6, 1e6)
TWIST_WEIGHT_RANGE = (0.0, 100.0)  # distance swing_twist's weight of the twist
POWER_RANGE = (0.05, 100.0)  # mode fitted's Shepard power, as the garment's setting allows it
MAX_THRESHOLD = 1e6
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
    size = len(name.encode("utf-8"))
    if size > MAX_NAME_BYTES:
        return f"{what} {name[:40]!r}... is {size} bytes long: Blender keeps names of at most {MAX_NAME_BYTES} bytes"
    return None
