"""Motion onto the garments' armatures: a BVH clip, another armature in a .blend, or a Kinect v2
table, retargeted through the bone map stored on the armature or found from the presets; and the
Retarget panel's steps on that bone map and source."""
import codecs
import locale
import math
import os
import sys
import tempfile
from dataclasses import dataclass

import bpy

from ...core import bone_map_io, bvh_motion, bvh_units, kinect_table, limits
from .. import garment as garment_model
from ..retarget import transfer
from .errors import PipelineError, Progress, blender_report
from .scene import frame_range


@dataclass
class MotionSource:
    """At most one of ``bvh``, ``source_armature`` (``NAME`` or ``FILE.blend:NAME``) and
    ``kinect``; the others are how to read it."""
    bvh: str = None
    source_armature: str = None
    kinect: str = None
    fbx: str = None
    bvh_scale: float = None  # None: the clip's unit, from its skeleton's height (core.bvh_units)
    kinect_rest_frame: int = 0
    mode: str = "bake"  # or "live": constraints instead of a baked action
    bone_map: str = None  # a bone map file (core.bone_map_io) instead of the presets' detection

    def given(self):
        return [name for name in ("bvh", "source_armature", "kinect", "fbx") if getattr(self, name)]


def import_bvh(path, scale):
    """An armature with the clip's motion, by Blender's own BVH importer. The clip is checked
    first, read as the importer reads it (``core.bvh_motion``): one it cannot play is one error;
    where the file's counts or header disagree with what the importer reads, a warning says what
    is used; values that are not finite or absurdly large are held at their channel's last good
    value, with a warning. A mended clip (held values, a right Frames count, no byte-order mark)
    is imported from a copy; the file itself is never changed."""
    import addon_utils

    text = _read_bvh(path)
    if scale is not None and not (scale > 0 and math.isfinite(scale) and scale <= 1e4):
        raise PipelineError(f"--bvh-scale must be a positive number up to 10000, got {scale}")
    try:
        clip = bvh_motion.check(text, path)
    except bvh_motion.BvhError as error:
        raise PipelineError(str(error)) from None
    if scale is None:
        scale = clip_scale(clip.text, path)
    encoding = locale.getpreferredencoding(False)
    if not clip.text.isascii() and codecs.lookup(encoding).name != "utf-8":
        # The importer opens the file in the system's encoding: UTF-8 names would be misread.
        raise PipelineError(f"{path}: its names are not ASCII, and Blender's BVH importer reads files in this "
                            f"system's {encoding} encoding: run with a UTF-8 locale (LANG=C.UTF-8)")
    for warning in clip.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    addon_utils.enable("io_anim_bvh", default_set=False)
    before = set(bpy.data.objects)
    with tempfile.TemporaryDirectory() as folder:
        source = path
        if clip.changed:
            source = os.path.join(folder, os.path.basename(path))  # the mended copy; the armature keeps the clip's name
            with open(source, "w", encoding="utf-8", newline="\n") as handle:
                handle.write(clip.text)
        try:
            bpy.ops.import_anim.bvh(filepath=os.path.abspath(source), global_scale=scale, use_fps_scale=True,
                                    update_scene_fps=False, update_scene_duration=True, rotate_mode="QUATERNION")
        except (RuntimeError, ValueError, IndexError, KeyError) as error:
            # Not expected after the check: then the message line of Blender's report.
            raise PipelineError(f"{path}: Blender's BVH importer could not read it ({blender_report(error)})") from None
    created = [o for o in bpy.data.objects if o not in before and o.type == "ARMATURE"]
    if not created:
        raise PipelineError(f"{path}: the BVH importer made no armature")
    return created[0]


def clip_scale(text, path):
    """The scale of a clip with no ``--bvh-scale``: its unit, found from its skeleton's height
    (``core.bvh_units``), said in one line."""
    try:
        height = bvh_units.rest_height(text, path)
        name, scale, message = bvh_units.unit_of(height)
    except bvh_units.BvhUnitsError as error:
        raise PipelineError(f"{error}; pass --bvh-scale") from None
    if message:
        print(f"warning: {path}: {message}", file=sys.stderr)
    else:
        print(f"{os.path.basename(path)}: a skeleton {height:.4g} units tall, read as {name} "
              f"(--bvh-scale {scale:.4g}, {height * scale:.2f} m)", file=sys.stderr)
    return scale


def _read_bvh(path):
    """The clip's text: a regular UTF-8 text file within the size limit, with its byte-order
    mark if it has one (Blender's importer does not read a file that has one)."""
    if not os.path.isfile(path):
        raise PipelineError(f"{path}: no such BVH file")
    text = limits.read_text(path, PipelineError, "BVH file")
    with open(path, "rb") as handle:
        return ("\ufeff" + text) if handle.read(3) == codecs.BOM_UTF8 else text


def read_bone_map(path):
    """A bone map file's pairs (``core.bone_map_io``), or a PipelineError saying why not."""
    try:
        return bone_map_io.read(path)[0]
    except bone_map_io.BoneMapError as error:
        raise PipelineError(str(error)) from None


def import_fbx(path):
    """The armature of an FBX clip (Mixamo's download format), with its motion, by Blender's own
    FBX importer; the scene's frame range becomes the clip's. The one armature with an action
    (of several, the one with most bones)."""
    import addon_utils

    if not os.path.isfile(path):
        raise PipelineError(f"{path}: no such FBX file")
    if os.path.getsize(path) > limits.MAX_FILE_BYTES:
        raise PipelineError(f"{path}: larger than {limits.MAX_FILE_BYTES // 2**20} MiB: more than any clip needs")
    with open(path, "rb") as handle:
        head = handle.read(23)
    if not (head.startswith(b"Kaydara FBX Binary") or b"FBX" in head or head.lstrip().startswith(b";")):
        raise PipelineError(f"{path}: not an FBX file")
    addon_utils.enable("io_scene_fbx", default_set=False)
    before = set(bpy.data.objects)
    try:
        bpy.ops.import_scene.fbx(filepath=os.path.abspath(path), automatic_bone_orientation=True)
    except (RuntimeError, ValueError, IndexError, KeyError, TypeError, AttributeError) as error:
        for o in [o for o in bpy.data.objects if o not in before]:
            bpy.data.objects.remove(o)
        last = [line for line in str(error).strip().splitlines() if line.strip()][-1:] or [type(error).__name__]
        raise PipelineError(f"{path}: Blender's FBX importer could not read it ({last[0].strip()})") from None
    made = [o for o in bpy.data.objects if o not in before]
    armatures = [o for o in made if o.type == "ARMATURE"]
    animated = [o for o in armatures if o.animation_data and o.animation_data.action]
    if not animated:
        for o in made:
            bpy.data.objects.remove(o)
        raise PipelineError(f"{path}: no animated armature in the file" + (" (an armature without motion)" if armatures else ""))
    source = max(animated, key=lambda o: len(o.data.bones))
    start, end = (int(round(v)) for v in source.animation_data.action.frame_range)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = start, max(end, start)
    for o in made:
        if o != source:  # the source is hidden once followed: a hidden armature does not move
            o.hide_render = o.hide_viewport = True
    return source


def retarget_bvh(path, scale, garments, frames=None, mode="bake", mapping=None):
    """Import a clip and make each garment's armature follow it (bone map from presets, or ``mapping``)."""
    source = import_bvh(path, scale)
    retarget(source, garments, frames, mode, label=path, mapping=mapping)
    source.hide_render = source.hide_viewport = True
    return source


def retarget(source, garments, frames=None, mode="bake", label=None, mapping=None):
    """Make each garment's armature follow ``source`` (an armature object) through ``mapping``
    (source bone -> target bone, checked against both skeletons and the garments' joints), or
    the bone map stored on the kimono armature or detected from both skeletons' presets: baked
    over ``frames`` (A:B text, default the scene's range) or live with constraints."""
    scene = bpy.context.scene
    label = label or source.name
    given_map = mapping
    done = set()
    for garment in garments:
        target = garment_model.armature_of(garment)
        if target is None or target.name in done:
            continue
        try:
            if given_map is not None:
                transfer.check_map(given_map, source, target, garments)
                mapping = given_map
            else:
                mapping = transfer.map_for(source, target)
            if mode == "live":
                bones = transfer.constrain_live(source, target, mapping)
            else:
                start, end = frame_range(frames, scene)[:2]
                bones = transfer.bake_retarget(scene, source, target, start, end,
                                                  Progress("retarget frame", end - start + 1), bone_map=mapping)
        except ValueError as error:
            raise PipelineError(f"{label}: {error}") from None
        print(f"retargeted {len(bones)} bones of {source.name!r} onto {target.name!r} ({mode})", file=sys.stderr)
        done.add(target.name)
    return source


def retarget_kinect(path, garments, frames=None, rest_frame=0):
    """Drive each garment's armature from a Kinect v2 table (joint positions per timestamp, and
    orientations where present: their twist is taken relative to the table's ``rest_frame``)."""
    scene = bpy.context.scene
    if not os.path.isfile(path):
        raise PipelineError(f"{path}: no such Kinect table")
    try:
        recording = kinect_table.read_csv(path)
        _, positions, orientations = kinect_table.resample(recording, scene.render.fps / scene.render.fps_base)
    except kinect_table.KinectTableError as error:
        raise PipelineError(str(error)) from None
    if recording.held:
        print(f"warning: {path}: broken tracking held at the last good sample: "
              + "; ".join(f"{joint} in rows {kinect_table.ranges_text(rows)}" for joint, rows in recording.held.items()),
              file=sys.stderr)
    directions = kinect_table.bone_directions(positions)
    oriented = kinect_table.bone_frames(positions, orientations)
    count = len(next(iter(positions.values())))
    if oriented and not 0 <= rest_frame < count:
        raise PipelineError(f"--kinect-rest-frame {rest_frame}: the table has {count} frames at the scene's rate")
    start = frame_range(frames, scene)[0]
    for target in {garment_model.armature_of(g) for g in garments} - {None}:
        found = transfer.detect(target)
        if not found.preset:
            raise PipelineError(f"{target.name}: {found.message}")
        by_bone = {found.bones[role]: d for role, d in directions.items() if role in found.bones}
        if not by_bone:
            raise PipelineError(f"{path}: no bone of {target.name!r} has both its joints in the table")
        with_twist = {found.bones[role]: f for role, f in oriented.items() if role in found.bones}
        transfer.bake_directions(scene, target, by_bone, start, frames=with_twist, rest_index=rest_frame)
        scene.frame_start, scene.frame_end = start, start + count - 1
        print(f"drove {len(by_bone)} bones of {target.name!r} from {path} ({count} frames, "
              f"{len(with_twist)} with twist from orientations)", file=sys.stderr)


# ---------------------------------------------------------------------------------------------
# The Retarget panel's steps: onto the kimono armature ``target``, from the source armature set
# on it and through the bone map stored on it (``Object.kimono_retarget``).

def detect_bone_map(target):
    """Fill ``target``'s bone map from the skeleton presets detected in both armatures' bone
    names. The map and what was found in each: ``(mapping, source's, target's)``."""
    try:
        mapping, found_source, found_target = transfer.detect_map(target.kimono_retarget.source, target)
    except ValueError as error:
        raise PipelineError(str(error)) from None
    transfer.store_map(target, mapping, found_source.preset, found_target.preset)
    return mapping, found_source, found_target


def add_bone_pair(target):
    """An empty row at the end of ``target``'s bone map, to fill in the panel."""
    target.kimono_retarget.bone_map.add()


def remove_bone_pair(target, index):
    """Remove the row ``index`` of ``target``'s bone map (no such row: nothing)."""
    bone_map = target.kimono_retarget.bone_map
    if 0 <= index < len(bone_map):
        bone_map.remove(index)


def write_bone_map(target, path):
    """Write ``target``'s bone map to the file ``path`` (``core.bone_map_io``, with the presets
    detected); the pairs written."""
    settings, mapping = target.kimono_retarget, transfer.stored_map(target)
    text = bone_map_io.format_map(mapping, settings.source_preset, settings.target_preset)
    try:
        with open(path, "w", encoding="utf-8") as handle:
            handle.write(text)
    except OSError as error:
        raise PipelineError(f"{path}: {error.strerror or error}") from None
    return mapping


def import_bone_map(target, path, garments):
    """Read the bone map file ``path`` into ``target``'s bone map, checked first against both
    skeletons and the joints of those of ``garments`` it drives (a map that does not fit
    changes nothing). The pairs read."""
    try:
        mapping, source_preset, target_preset = bone_map_io.read(path)
        transfer.check_map(mapping, target.kimono_retarget.source, target, garments, path)
    except bone_map_io.BoneMapError as error:
        raise PipelineError(str(error)) from None
    transfer.store_map(target, mapping, source_preset, target_preset)
    return mapping


def follow_source(scene, target, method):
    """Make ``target`` follow its source armature's world pose through its bone map (detected
    from the presets, and stored, when it has none): keyed over the scene's frame range, the
    scene left at its frame (``"BAKE"``), or live with constraints (``"LIVE"``). The bones that
    follow."""
    source = target.kimono_retarget.source
    try:
        mapping = transfer.map_for(source, target)
        if not len(target.kimono_retarget.bone_map):
            transfer.store_map(target, mapping)
        if method == "LIVE":
            return transfer.constrain_live(source, target, mapping)
        frame = scene.frame_current
        bones = transfer.bake_retarget(scene, source, target, scene.frame_start, scene.frame_end, bone_map=mapping)
        scene.frame_set(frame)
        return bones
    except ValueError as error:
        raise PipelineError(str(error)) from None


def stop_live(target):
    """Remove ``target``'s live retarget constraints; the bones they held go back to rest."""
    transfer.remove_live(target)


def source_armature(text):
    """``NAME`` (an armature in the scene) or ``FILE.blend:NAME`` (appended from that file)."""
    path, _, name = text.rpartition(":") if ".blend:" in text else ("", "", text)
    if path:
        if not os.path.isfile(path):
            raise PipelineError(f"--source-armature {text}: no such .blend file")
        with bpy.data.libraries.load(os.path.abspath(path), link=False) as (available, into):
            if name not in available.objects:
                raise PipelineError(f"--source-armature {text}: {path} has no object {name!r}")
            into.objects = [name]
        source = into.objects[0]
        bpy.context.scene.collection.objects.link(source)
    else:
        source = bpy.data.objects.get(name)
    if source is None or source.type != "ARMATURE":
        raise PipelineError(f"--source-armature {text}: no armature object of that name")
    return source


def apply_motion(motion, garments, frames=None):
    """Drive the garments' armatures from ``motion`` (a MotionSource), if it names a source."""
    if motion is None:
        return
    given = motion.given()
    if len(given) > 1:
        raise PipelineError("give only one of --bvh, --fbx, --source-armature, --kinect")
    if motion.bone_map and (not given or motion.kinect):
        raise PipelineError("--bone-map goes with a skeleton's motion: --bvh, --fbx or --source-armature")
    mapping = read_bone_map(motion.bone_map) if motion.bone_map else None
    if motion.bvh:
        retarget_bvh(motion.bvh, motion.bvh_scale, garments, frames, motion.mode, mapping)
    elif motion.fbx:
        source = retarget(import_fbx(motion.fbx), garments, frames, motion.mode, label=motion.fbx, mapping=mapping)
        source.hide_render = source.hide_viewport = True
    elif motion.source_armature:
        retarget(source_armature(motion.source_armature), garments, frames, motion.mode, mapping=mapping)
    elif motion.kinect:
        retarget_kinect(motion.kinect, garments, frames, motion.kinect_rest_frame)
