"""Output paths checked before any work: a name the file system takes, no link where the command
would write. So a long bake or export never ends in an ``OSError`` at the very end, and a
command never writes through a link into a place the user did not name. Pure Python."""
import os

MAX_COMPONENT_BYTES = 255  # one name in a path: the limit of ext4, APFS, NTFS and most others
MAX_PATH_BYTES = 4000  # a whole path: under Linux's 4,096 with room for a temporary suffix
PARTIAL_SUFFIX_BYTES = 32  # what a temporary name adds to a file's own name (".NAME.partial.blend")


def output_problem(path, what="output"):
    """A one-line message when ``path`` cannot be written as a new or replaced output, else None:
    a name too long for the file system (with room for the temporary name it is first written
    under), a path too long, a name that cannot be encoded, or a symbolic link at the path."""
    try:
        encoded = os.fsencode(os.path.abspath(path))
    except UnicodeError:
        return f"{what} {path!r}: the name cannot be written on this file system (not valid text)"
    if len(encoded) > MAX_PATH_BYTES:
        return f"{what} {path[:40]!r}...: the path is {len(encoded):,} bytes long, more than {MAX_PATH_BYTES:,}"
    parts = [p for p in encoded.split(b"/") if p]
    for part in parts[:-1]:
        if len(part) > MAX_COMPONENT_BYTES:
            return (f"{what} {path[:40]!r}...: a folder name is {len(part)} bytes long, "
                    f"more than the file system's {MAX_COMPONENT_BYTES}")
    if parts and len(parts[-1]) + PARTIAL_SUFFIX_BYTES > MAX_COMPONENT_BYTES:
        return (f"{what} {path[:40]!r}...: the name is {len(parts[-1])} bytes long; at most "
                f"{MAX_COMPONENT_BYTES - PARTIAL_SUFFIX_BYTES} (it is first written under a longer temporary name)")
    if os.path.islink(path):
        return f"{what} {path}: is a symbolic link; name the file or folder it points to, or another path"
    return None
