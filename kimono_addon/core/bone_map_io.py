"""Bone maps as files: which bone of a motion's skeleton drives which bone of the garment's
armature, saved once and used again (the tab's Export / Import Bone Map, ``--bone-map`` on the
command line). JSON, checked before anything is changed:

    {"format": 1, "source_preset": "BIOVISION", "target_preset": "CMU",
     "bones": {"LeftCollar": "LeftShoulder", "LeftShoulder": "LeftArm", "LeftElbow": "LeftForeArm", ...}}

``bones`` maps source bone to target bone; the presets are what was detected when the map was
made (informative, may be empty). Pure Python.
"""
import json

from . import limits

FORMAT_VERSION = 1
MAX_PAIRS = 10_000  # more bones than any skeleton has


class BoneMapError(ValueError):
    """A bone map that cannot be used: one line saying where and why."""


def parse(text, source="bone map"):
    """``(mapping, source_preset, target_preset)`` from a bone map's JSON text."""
    data = limits.load_json(text, BoneMapError, source, "bone map")
    if not isinstance(data, dict):
        raise BoneMapError(f"{source}: a bone map is a JSON object with 'bones'")
    version = data.get("format", FORMAT_VERSION)
    if type(version) is not int or version != FORMAT_VERSION:  # not True, not 1.0: bool and float compare equal to 1
        raise BoneMapError(f"{source}: format {_short(version)} is not one this version reads ({FORMAT_VERSION})")
    bones = data.get("bones")
    if not isinstance(bones, dict) or not bones:
        raise BoneMapError(f"{source}: 'bones' must be a non-empty object mapping source bone to target bone")
    if len(bones) > MAX_PAIRS:
        raise BoneMapError(f"{source}: {len(bones)} pairs, more than any skeleton has ({MAX_PAIRS})")
    driven = {}
    for source_bone, target_bone in bones.items():
        if not isinstance(target_bone, str) or not source_bone or not target_bone:
            raise BoneMapError(f"{source}: bone {_short(source_bone)} maps to {_short(target_bone)}: "
                               "both must be bone names")
        for name in (source_bone, target_bone):
            problem = limits.name_error(name, "bone")
            if problem:
                raise BoneMapError(f"{source}: {problem}")
        if target_bone in driven:
            raise BoneMapError(f"{source}: target bone {target_bone!r} is mapped twice (from {driven[target_bone]!r} "
                               f"and {source_bone!r}); a bone follows one bone")
        driven[target_bone] = source_bone
    presets = []
    for key in ("source_preset", "target_preset"):
        value = data.get(key, "")
        if not isinstance(value, str):
            raise BoneMapError(f"{source}: {key} must be text, got {_short(value)}")
        problem = limits.name_error(value, key)
        if problem:
            raise BoneMapError(f"{source}: {problem}")
        presets.append(value)
    return dict(bones), presets[0], presets[1]


def _short(value, size=60):
    text = repr(value)
    return text if len(text) <= size else text[:size] + "..."


def read(path):
    """``parse`` of the file at ``path`` (a regular UTF-8 text file of bounded size)."""
    try:
        text = limits.read_text(path, BoneMapError, "bone map")
    except OSError as error:
        raise BoneMapError(f"{path}: {error.strerror or error}") from None
    return parse(text, path)


def format_map(mapping, source_preset="", target_preset=""):
    """The JSON text of a bone map (what ``parse`` reads back)."""
    return json.dumps({"format": FORMAT_VERSION, "source_preset": source_preset, "target_preset": target_preset,
                       "bones": dict(mapping)}, indent=1) + "\n"


def check(mapping, source_bones, target_bones, driving_bones, source="bone map"):
    """A map fits two skeletons: every bone it names is there, and it drives every bone the
    garment's joints read (``driving_bones``). Raises ``BoneMapError`` naming what does not."""
    absent = [b for b in mapping if b not in source_bones]
    if absent:
        raise BoneMapError(f"{source}: source bone {absent[0]!r} is not in the motion's skeleton"
                           + (f" ({len(absent)} bones are not)" if len(absent) > 1 else ""))
    absent = [b for b in mapping.values() if b not in target_bones]
    if absent:
        raise BoneMapError(f"{source}: target bone {absent[0]!r} is not in the garment's armature"
                           + (f" ({len(absent)} bones are not)" if len(absent) > 1 else ""))
    undriven = [b for b in driving_bones if b not in mapping.values()]
    if undriven:
        raise BoneMapError(f"{source}: nothing drives {', '.join(repr(b) for b in undriven)}, which the garment's joints "
                           "read: map a bone of the motion onto each (both arms)")
