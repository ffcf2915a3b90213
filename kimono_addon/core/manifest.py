"""The target-shape manifest (JSON): parsed and checked completely before anything is imported.

Every problem is reported as a ``ManifestError`` naming the file and, where it applies, the
target or joint and the offending numbers.
"""
import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

from . import limits, quaternion
from .database import DEFAULT_TWIST_WEIGHT, DISTANCES
from .joints import DEFAULT_THRESHOLD, KINECT_JOINTS
from .obj_io import ObjError, read_bytes
from .ratios import FALLBACKS, MODES

FORMAT_VERSION = 1
SPACES = ("posed", "rest")


class ManifestError(ValueError):
    pass


@dataclass(frozen=True)
class JointSpec:
    name: str
    bone: str
    threshold: float
    region: str  # "" when the region is to be generated from skin weights
    power: float = 2.0  # mode "fitted"
    region_weights: str = ""  # absolute path of the region's weights (one per vertex), or ""
    distance: str = "rotation"  # database.DISTANCES
    twist_weight: float = DEFAULT_TWIST_WEIGHT  # of distance "swing_twist"


@dataclass(frozen=True)
class TargetSpec:
    name: str
    joint: str
    rotation: tuple  # unit quaternion w, x, y, z
    space: str
    shape_file: str = ""  # absolute path, or "" when the shape is a mesh object
    shape_object: str = ""
    pose: dict = field(default_factory=dict)  # bone -> unit quaternion, the full pose of a posed shape


@dataclass(frozen=True)
class Manifest:
    path: str
    joints: dict  # name -> JointSpec, in file order
    targets: tuple
    obj_up: str = "Y"
    obj_scale: float = 1.0
    mode: str = ""  # "" = keep the garment's current setting
    fallback: str = ""


def parse_rotation(spec, where):
    """``{"quaternion": [w, x, y, z]}`` or ``{"euler_deg": [x, y, z], "order": "XYZ"}`` -> unit wxyz."""
    if not isinstance(spec, dict):
        raise ManifestError(f"{where}: rotation must be an object with 'quaternion' or 'euler_deg', got {spec!r}")
    try:
        if "quaternion" in spec:
            values = _numbers(spec["quaternion"], 4, f"{where}: rotation.quaternion")
            return tuple(float(v) for v in quaternion.as_unit(values))
        if "euler_deg" in spec:
            values = _numbers(spec["euler_deg"], 3, f"{where}: rotation.euler_deg")
            order = spec.get("order", "XYZ")
            if not isinstance(order, str):
                raise ManifestError(f"{where}: rotation.order must be a string like 'XYZ', got {order!r}")
            return tuple(float(v) for v in quaternion.from_euler(np.radians(values), order))
    except quaternion.QuaternionError as error:
        raise ManifestError(f"{where}: {error}") from None
    raise ManifestError(f"{where}: rotation needs 'quaternion' [w, x, y, z] or 'euler_deg' [x, y, z], got keys {sorted(spec)}")


def _finite(value):
    """The number as a float when it is one a double holds (a huge JSON integer is not), else None."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return None
    try:
        value = float(value)
    except OverflowError:
        return None
    return value if math.isfinite(value) else None


def _numbers(values, count, where):
    if not isinstance(values, list) or len(values) != count or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in values
    ):
        raise ManifestError(f"{where} must be a list of {count} numbers, got {_short(values)}")
    numbers = [_finite(v) for v in values]
    if None in numbers or max(abs(v) for v in numbers) > 1e12:
        raise ManifestError(f"{where} has a value that is not finite or is absurdly large: {_short(values)}")
    return numbers


def _short(value, size=80):
    text = repr(value)
    return text if len(text) <= size else text[:size] + "..."


def _string(value, where, allow_empty=False):
    if not isinstance(value, str) or (not value and not allow_empty):
        raise ManifestError(f"{where} must be a non-empty string, got {_short(value)}")
    return value


def _name(value, where):
    """A string Blender keeps whole as a name (a shape key, a vertex group, a bone)."""
    value = _string(value, where)
    problem = limits.name_error(value, where)
    if problem:
        raise ManifestError(problem)
    return value


def _choice(data, key, choices, where):
    value = data.get(key, "")
    if value and value not in choices:
        raise ManifestError(f"{where}: '{key}' must be one of {', '.join(choices)}, got {value!r}")
    return value


def load(path):
    """Read and check a manifest file; paths in it are resolved relative to the file."""
    path = os.path.abspath(path)
    try:
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except FileNotFoundError:
        raise ManifestError(f"{path}: manifest file not found") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ManifestError(f"{path}: cannot be read ({error})") from None
    return loads(text, path)


def loads(text, path):
    """Check a manifest's JSON text (``load`` without the file); paths in it are resolved relative
    to ``path``."""
    data = limits.load_json(text, ManifestError, path, "manifest")
    try:  # every name and path in it is text Blender and the file system can hold
        json.dumps(data, ensure_ascii=False).encode("utf-8")
    except UnicodeEncodeError as error:
        near = error.object[max(0, error.start - 30):error.end + 10]
        raise ManifestError(f"{path}: a string in it is not valid text (a lone surrogate, in {near!r})") from None
    return parse(data, path)


def parse(data, path):
    if not isinstance(data, dict):
        raise ManifestError(f"{path}: the manifest must be a JSON object")
    if type(data.get("format")) is not int or data.get("format") != FORMAT_VERSION:  # not True, not 1.0
        raise ManifestError(f"{path}: 'format' must be {FORMAT_VERSION}, got {data.get('format')!r}")
    obj_up = data.get("obj_up", "Y")
    if obj_up not in ("Y", "Z"):
        raise ManifestError(f"{path}: 'obj_up' must be 'Y' or 'Z', got {obj_up!r}")
    obj_scale = _finite(data.get("obj_scale", 1.0))
    low, high = limits.OBJ_SCALE_RANGE
    if obj_scale is None or not low <= obj_scale <= high:
        raise ManifestError(f"{path}: 'obj_scale' must be a positive number from {low:g} to {high:g}, "
                            f"got {_short(data.get('obj_scale'))}")
    joints = _parse_joints(data.get("joints"), path)
    targets = _parse_targets(data.get("targets"), joints, path)
    return Manifest(
        path=path,
        joints=joints,
        targets=targets,
        obj_up=obj_up,
        obj_scale=float(obj_scale),
        mode=_choice(data, "mode", MODES, path),
        fallback=_choice(data, "fallback", FALLBACKS, path),
    )


def _positive(spec, key, default, where, low=0.0, high=limits.MAX_THRESHOLD):
    """A positive number in (0, high], and at least ``low`` when one is given."""
    value = _finite(spec.get(key, default))
    if value is None or value <= 0.0 or value < low or value > high:
        raise ManifestError(f"{where}: {key} must be a positive number from {low:g} to {high:g}, "
                            f"got {_short(spec.get(key, default))}")
    return value


def _twist_weight(spec, where):
    low, high = limits.TWIST_WEIGHT_RANGE
    value = _finite(spec.get("twist_weight", DEFAULT_TWIST_WEIGHT))
    if value is None or not low <= value <= high:
        raise ManifestError(f"{where}: twist_weight must be a number from {low:g} to {high:g}, "
                            f"got {_short(spec.get('twist_weight'))}")
    return value


def _parse_joints(raw, path):
    if not isinstance(raw, dict) or not raw:
        raise ManifestError(f"{path}: 'joints' must be an object mapping joint names to {{'bone': ...}}")
    joints = {}
    for name, spec in raw.items():
        where = f"{path}: joint {name!r}"
        if name not in KINECT_JOINTS:
            raise ManifestError(f"{where} is not a Kinect v2 joint name (one of {', '.join(KINECT_JOINTS)})")
        if not isinstance(spec, dict):
            raise ManifestError(f"{where} must be an object like {{'bone': 'RightArm'}}, got {spec!r}")
        joints[name] = JointSpec(
            name=name,
            bone=_name(spec.get("bone"), f"{where}: bone"),
            threshold=_positive(spec, "threshold", DEFAULT_THRESHOLD, where),
            region=_name(spec["region"], f"{where}: region") if spec.get("region", "") != "" else "",
            power=_positive(spec, "power", 2.0, where, *limits.POWER_RANGE),
            region_weights=_relative_file(spec.get("region_weights", ""), path, f"{where}: region_weights"),
            distance=_choice(spec, "distance", DISTANCES, where) or "rotation",
            twist_weight=_twist_weight(spec, where),
        )
    return joints


def _relative_file(value, path, where):
    """A file named relative to the manifest, as an absolute path ("" when not given)."""
    value = _string(value, where, allow_empty=True)
    return os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)), value)) if value else ""


def read_weights(path, vertex_count):
    """A region's weights: a text file (gzipped or not) of one number in [0, 1] per vertex."""
    try:
        data = read_bytes(path)
    except FileNotFoundError:
        raise ManifestError(f"{path}: file not found") from None
    except (OSError, ObjError) as error:
        raise ManifestError(f"{path}: cannot be read ({error})") from None
    try:
        weights = np.array(data.split(), dtype=float)
    except ValueError:
        raise ManifestError(f"{path}: region weights must be numbers, one per vertex") from None
    if len(weights) != vertex_count:
        raise ManifestError(f"{path}: {len(weights)} region weights, the garment has {vertex_count} vertices")
    if not np.all(np.isfinite(weights)) or weights.min(initial=0.0) < 0.0 or weights.max(initial=0.0) > 1.0:
        raise ManifestError(f"{path}: region weights must be finite numbers from 0 to 1")
    return weights


def _parse_targets(raw, joints, path):
    if not isinstance(raw, list) or not raw:
        raise ManifestError(f"{path}: 'targets' must be a non-empty list")
    base = os.path.dirname(path)
    targets, seen = [], set()
    for index, spec in enumerate(raw):
        if not isinstance(spec, dict):
            raise ManifestError(f"{path}: target #{index + 1} must be an object, got {spec!r}")
        name = _name(spec.get("name"), f"{path}: target #{index + 1} name")
        where = f"{path}: target {name!r}"
        if name in seen:
            raise ManifestError(f"{where} appears twice")
        if name == "Basis":
            raise ManifestError(f"{where}: 'Basis' is the name of the garment's rest shape key")
        seen.add(name)
        joint = spec.get("joint")
        if joint not in joints:
            raise ManifestError(f"{where}: joint {joint!r} is not listed under 'joints' ({', '.join(joints)})")
        space = spec.get("space", "posed")
        if space not in SPACES:
            raise ManifestError(f"{where}: space must be 'posed' or 'rest', got {space!r}")
        rotation = parse_rotation(spec.get("rotation"), where)
        shape = spec.get("shape")
        shape_file = shape_object = ""
        if isinstance(shape, str) and shape:
            shape_file = os.path.normpath(os.path.join(base, shape))
        elif isinstance(shape, dict) and isinstance(shape.get("object"), str) and shape["object"]:
            shape_object = shape["object"]
        else:
            raise ManifestError(f"{where}: shape must be a file path or {{'object': 'MeshName'}}, got {shape!r}")
        pose = _parse_pose(spec.get("pose", {}), joints[joint].bone, rotation, where)
        targets.append(TargetSpec(name, joint, rotation, space, shape_file, shape_object, pose))
    return tuple(targets)


def _parse_pose(raw, joint_bone, rotation, where):
    if not isinstance(raw, dict):
        raise ManifestError(f"{where}: pose must map bone names to rotations, got {raw!r}")
    pose = {bone: parse_rotation(spec, f"{where}: pose of bone {bone!r}") for bone, spec in raw.items()}
    if joint_bone in pose and quaternion.pose_distance(pose[joint_bone], rotation) > 1e-8:
        raise ManifestError(
            f"{where}: pose gives bone {joint_bone!r} the rotation {list(pose[joint_bone])}, "
            f"but the target's rotation is {list(rotation)}"
        )
    pose[joint_bone] = rotation
    return pose
