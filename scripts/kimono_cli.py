"""Kimono shape keys from the command line: build a scene, evaluate, render and bake.

Runs the same way inside Blender and with the bpy wheel:

    blender --background [SCENE.blend] --python scripts/kimono_cli.py -- COMMAND ARGS
    python scripts/kimono_cli.py COMMAND ARGS

Commands:
    build     garment + manifest + armature (BVH or .blend) -> a driven scene (.blend)
    evaluate  per-frame joint rotations, distances, ratios and key values as JSON lines
    render    PNG frames (and an MP4) with Cycles (CPU), Workbench or EEVEE
    bake      keyframe the ratios so the .blend plays without the add-on
"""
import argparse
import json
import math
import os
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class CliError(Exception):
    """Bad input: printed as one line, exit status 2."""


def main(argv=None):
    argv = _own_arguments(sys.argv if argv is None else argv)
    args = _parser().parse_args(argv)
    try:
        _load_addon()
        return args.handler(args) or 0
    except CliError as error:
        print(f"kimono_cli: error: {error}", file=sys.stderr)
        return 2


def _own_arguments(argv):
    # Inside Blender, our arguments follow '--'; with the bpy wheel they are argv[1:].
    if "--" in argv:
        return argv[argv.index("--") + 1:]
    return argv[1:]


def _load_addon():
    import bpy

    if hasattr(bpy.types.Object, "kimono"):
        return  # enabled as an installed extension already
    if REPO not in sys.path:
        sys.path.insert(0, REPO)
    import kimono_addon

    kimono_addon.register()


# ---------------------------------------------------------------------------------------------
# Shared steps


def _open(path):
    import bpy

    if path:
        if not os.path.isfile(path):
            raise CliError(f"{path}: no such .blend file")
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(path))
    elif not bpy.data.filepath:
        raise CliError("give a .blend file (or open one: blender --background SCENE.blend --python ...)")


def _open_driven_scene(args):
    """What evaluate, render and bake start from: the scene, its garments (following the motion
    source if one is given) and the frame range."""
    import bpy

    _open(args.blend)
    garments = _garments(args.garment)
    _retarget_from_args(args, garments)
    scene = bpy.context.scene
    return scene, garments, _frame_range(args.frames, scene)


def _garments(name=None):
    import bpy

    found = [o for o in bpy.context.scene.objects if o.type == "MESH" and len(o.kimono.targets)]
    if name:
        found = [o for o in found if o.name == name]
        if not found:
            raise CliError(f"no driven garment named {name!r} in the scene")
    if not found:
        raise CliError("the scene has no garment with kimono targets: run 'build' or import targets first")
    return found


def _frame_range(text, scene):
    """``A:B`` or ``A:B:STEP`` -> (start, end, step); the scene's range when not given."""
    if not text:
        return scene.frame_start, scene.frame_end, 1
    try:
        parts = [int(v) for v in text.split(":")]
        start, end = parts[:2]
        step = parts[2] if len(parts) == 3 else 1
        if len(parts) not in (2, 3) or step < 1:
            raise ValueError
    except ValueError:
        raise CliError(f"--frames must look like A:B or A:B:STEP (e.g. 1:48), got {text!r}") from None
    if end < start:
        raise CliError(f"--frames {text}: the end is before the start")
    return start, end, step


def _check_writable(path, overwrite):
    if os.path.exists(path) and not overwrite:
        raise CliError(f"{path} exists: pass --overwrite to replace it")
    os.makedirs(os.path.dirname(os.path.abspath(path)) or ".", exist_ok=True)


class Progress:
    """One line per step with the rate and the time left, to stderr."""

    def __init__(self, label, total):
        self.label, self.total, self.start = label, total, time.perf_counter()

    def __call__(self, done, total=None, note=""):
        elapsed = time.perf_counter() - self.start
        left = elapsed / done * (self.total - done) if done else 0.0
        print(f"{self.label} {done}/{self.total}  {elapsed:6.1f} s  ETA {left:6.1f} s {note}", file=sys.stderr, flush=True)


def _import_bvh(path, scale):
    import addon_utils
    import bpy

    if not os.path.isfile(path):
        raise CliError(f"{path}: no such BVH file")
    addon_utils.enable("io_anim_bvh", default_set=False)
    before = set(bpy.data.objects)
    try:
        bpy.ops.import_anim.bvh(filepath=os.path.abspath(path), global_scale=scale, use_fps_scale=True,
                                update_scene_fps=False, update_scene_duration=True, rotate_mode="QUATERNION")
    except RuntimeError as error:
        raise CliError(f"{path}: Blender's BVH importer failed: {error}") from None
    created = [o for o in bpy.data.objects if o not in before and o.type == "ARMATURE"]
    if not created:
        raise CliError(f"{path}: the BVH importer made no armature")
    return created[0]


def _retarget_bvh(path, scale, garments, frames=None, mode="bake"):
    """Import a clip and make each garment's armature follow it (bone map from presets)."""
    source = _import_bvh(path, scale)
    retarget(source, garments, frames, mode, label=path)
    source.hide_render = source.hide_viewport = True
    return source


def retarget(source, garments, frames=None, mode="bake", label=None):
    """Make each garment's armature follow ``source`` (an armature object) through the bone map
    stored on the kimono armature or detected from both skeletons' presets: baked over ``frames``
    (A:B text, default the scene's range) or live with constraints."""
    import bpy

    from kimono_addon.blender import retargeting

    scene = bpy.context.scene
    label = label or source.name
    done = set()
    for garment in garments:
        target = garment.kimono.armature
        if target is None or target.name in done:
            continue
        try:
            mapping = retargeting.map_for(source, target)
            if mode == "live":
                bones = retargeting.constrain_live(source, target, mapping)
            else:
                start, end = _frame_range(frames, scene)[:2]
                bones = retargeting.bake_retarget(scene, source, target, start, end,
                                                  Progress("retarget frame", end - start + 1), bone_map=mapping)
        except ValueError as error:
            raise CliError(f"{label}: {error}") from None
        print(f"retargeted {len(bones)} bones of {source.name!r} onto {target.name!r} ({mode})", file=sys.stderr)
        done.add(target.name)
    return source


def _retarget_kinect(path, garments, frames=None, rest_frame=0):
    """Drive each garment's armature from a Kinect v2 table (joint positions per timestamp, and
    orientations where present: their twist is taken relative to the table's ``rest_frame``)."""
    import bpy

    from kimono_addon.blender import retargeting
    from kimono_addon.core import kinect_table, presets

    scene = bpy.context.scene
    if not os.path.isfile(path):
        raise CliError(f"{path}: no such Kinect table")
    try:
        recording = kinect_table.read_csv(path)
        _, positions, orientations = kinect_table.resample(recording, scene.render.fps / scene.render.fps_base)
    except kinect_table.KinectTableError as error:
        raise CliError(str(error)) from None
    directions = kinect_table.bone_directions(positions)
    oriented = kinect_table.bone_frames(positions, orientations)
    count = len(next(iter(positions.values())))
    if oriented and not 0 <= rest_frame < count:
        raise CliError(f"--kinect-rest-frame {rest_frame}: the table has {count} frames at the scene's rate")
    start = _frame_range(frames, scene)[0]
    for target in {g.kimono.armature for g in garments if g.kimono.armature is not None}:
        found = presets.detect([b.name for b in target.data.bones])
        if not found.preset:
            raise CliError(f"{target.name}: {found.message}")
        by_bone = {found.bones[role]: d for role, d in directions.items() if role in found.bones}
        if not by_bone:
            raise CliError(f"{path}: no bone of {target.name!r} has both its joints in the table")
        with_twist = {found.bones[role]: f for role, f in oriented.items() if role in found.bones}
        retargeting.bake_directions(scene, target, by_bone, start, frames=with_twist, rest_index=rest_frame)
        scene.frame_start, scene.frame_end = start, start + count - 1
        print(f"drove {len(by_bone)} bones of {target.name!r} from {path} ({count} frames, "
              f"{len(with_twist)} with twist from orientations)", file=sys.stderr)


def _source_armature(text):
    """``NAME`` (an armature in the scene) or ``FILE.blend:NAME`` (appended from that file)."""
    import bpy

    path, _, name = text.rpartition(":") if ".blend:" in text else ("", "", text)
    if path:
        if not os.path.isfile(path):
            raise CliError(f"--source-armature {text}: no such .blend file")
        with bpy.data.libraries.load(os.path.abspath(path), link=False) as (available, into):
            if name not in available.objects:
                raise CliError(f"--source-armature {text}: {path} has no object {name!r}")
            into.objects = [name]
        source = into.objects[0]
        bpy.context.scene.collection.objects.link(source)
    else:
        source = bpy.data.objects.get(name)
    if source is None or source.type != "ARMATURE":
        raise CliError(f"--source-armature {text}: no armature object of that name")
    return source


def _retarget_from_args(args, garments):
    """--bvh, --source-armature or --kinect, if given."""
    import bpy

    given = [a for a in ("bvh", "source_armature", "kinect") if getattr(args, a, None)]
    if len(given) > 1:
        raise CliError("give only one of --bvh, --source-armature, --kinect")
    if args.bvh:
        _retarget_bvh(args.bvh, args.bvh_scale, garments, args.frames, args.retarget_mode)
    elif args.source_armature:
        retarget(_source_armature(args.source_armature), garments, args.frames, args.retarget_mode)
    elif args.kinect:
        _retarget_kinect(args.kinect, garments, args.frames, args.kinect_rest_frame)


# ---------------------------------------------------------------------------------------------
# Commands


def cmd_build(args):
    import bpy

    if getattr(args, "body_guard_regions_only", False) and not getattr(args, "body_guard", None):
        raise CliError("--body-guard-regions-only needs --body-guard BODY")
    _check_writable(args.out, args.overwrite)
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    _load_addon()  # a factory start-up drops add-ons loaded before it
    armature = _load_armature(args)
    garment = _load_garment(args)
    bpy.ops.object.select_all(action="DESELECT")
    bpy.context.view_layer.objects.active = garment
    garment.select_set(True)
    try:
        bpy.ops.kimono.import_targets(filepath=os.path.abspath(args.manifest), armature_name=armature.name)
    except RuntimeError as error:
        raise CliError(str(error).removeprefix("Error: ").strip()) from None
    if getattr(args, "auto_regions", False):
        from kimono_addon.blender import fidelity_ops

        print("automatic regions: " + fidelity_ops.describe_regions(fidelity_ops.choose_regions(garment)))
    if getattr(args, "auto_thresholds", False):
        from kimono_addon.blender import fidelity_ops

        print("automatic thresholds: " + fidelity_ops.describe(fidelity_ops.choose_thresholds(garment)))
    if getattr(args, "auto_powers", False):
        from kimono_addon.blender import fidelity_ops

        print("automatic powers: " + fidelity_ops.describe(fidelity_ops.choose_powers(garment)))
    if getattr(args, "body_guard", None):
        _add_body_guard(garment, args.body_guard, args.body_guard_regions_only)
    _frame_range_from_action(bpy.context.scene, armature)
    bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.out))
    print(f"wrote {args.out}: garment {garment.name!r} with {len(garment.kimono.targets)} targets, "
          f"armature {armature.name!r}, frames {bpy.context.scene.frame_start}-{bpy.context.scene.frame_end}")


def _add_body_guard(garment, body_name, regions_only=False):
    import bpy

    from kimono_addon.blender import fidelity_ops

    body = bpy.data.objects.get(body_name)
    if body is None:
        meshes = sorted(o.name for o in bpy.data.objects if o.type == "MESH" and o != garment)
        raise CliError(f"--body-guard: no object named {body_name!r} (meshes: {', '.join(meshes) or 'none'})")
    try:
        fidelity_ops.add_body_guard(garment, body, regions_only=regions_only)
    except ValueError as error:
        raise CliError(f"--body-guard: {error}") from None
    where = "the joints' regions of " if regions_only else ""
    print(f"body guard: {where}{garment.name!r} kept outside {body.name!r}'s exposed skin")


def _frame_range_from_action(scene, armature):
    data = armature.animation_data
    if data is not None and data.action is not None:
        start, end = data.action.frame_range
        scene.frame_start, scene.frame_end = int(math.floor(start)), int(math.ceil(end))


def _load_armature(args):
    import bpy

    path = args.armature
    if path.lower().endswith(".bvh"):
        return _import_bvh(path, args.bvh_scale)
    if not path.lower().endswith(".blend") or not os.path.isfile(path):
        raise CliError(f"--armature {path}: give an existing .bvh or .blend file")
    with bpy.data.libraries.load(os.path.abspath(path), link=False) as (source, into):
        into.objects = list(source.objects)
    for obj in into.objects:
        if obj is not None and obj.name not in bpy.context.scene.objects:
            bpy.context.scene.collection.objects.link(obj)
    armatures = [o for o in into.objects if o is not None and o.type == "ARMATURE"]
    if args.armature_object:
        armatures = [o for o in armatures if o.name == args.armature_object]
    if len(armatures) != 1:
        names = ", ".join(o.name for o in armatures) or "none"
        raise CliError(f"--armature {path}: expected one armature object (found: {names}); choose with --armature-object")
    return armatures[0]


def _load_garment(args):
    import bpy

    from kimono_addon.core import manifest as manifest_io

    if args.garment.lower().endswith((".obj", ".obj.gz")) or os.path.sep in args.garment:
        if not os.path.isfile(args.garment):
            raise CliError(f"--garment {args.garment}: no such file")
        try:
            up = manifest_io.load(args.manifest).obj_up
        except manifest_io.ManifestError as error:
            raise CliError(str(error)) from None
        before = set(bpy.data.objects)
        bpy.ops.wm.obj_import(filepath=os.path.abspath(args.garment), up_axis=up,
                              forward_axis="NEGATIVE_Z" if up == "Y" else "Y",
                              use_split_objects=False, use_split_groups=False)
        made = [o for o in bpy.data.objects if o not in before and o.type == "MESH"]
        if len(made) != 1:
            raise CliError(f"--garment {args.garment}: expected one mesh, the OBJ importer made {len(made)}")
        return made[0]
    garment = bpy.data.objects.get(args.garment)
    if garment is None or garment.type != "MESH":
        raise CliError(f"--garment {args.garment}: not an OBJ file nor a mesh object in {args.armature}")
    return garment


def cmd_evaluate(args):
    import bpy

    from kimono_addon.blender import pose_reading, runtime

    scene, garments, (start, end, step) = _open_driven_scene(args)
    out = open(args.out, "w") if args.out else sys.stdout
    try:
        databases = {garment.name: runtime.database_of(garment) for garment in garments}
        for garment in garments:
            header = {"garment": garment.name, "frames": [start, end], "database": databases[garment.name].describe()}
            out.write(json.dumps(header) + "\n")
        for frame in range(start, end + 1, step):
            scene.frame_set(frame)
            depsgraph = bpy.context.evaluated_depsgraph_get()
            for garment in garments:
                record = _frame_record(garment, databases[garment.name], frame, depsgraph, runtime, pose_reading)
                out.write(json.dumps(record) + "\n")
    finally:
        if out is not sys.stdout:
            out.close()


def _frame_record(garment, database, frame, depsgraph, runtime, pose_reading):
    rig = garment.kimono.armature
    evaluated = rig.evaluated_get(depsgraph) if rig else None
    rotations = {j.name: (pose_reading.local_rotation(evaluated, j.bone) if evaluated else None) for j in database.joints}
    known = {k: v for k, v in rotations.items() if v is not None}
    evaluation = database.evaluate({j.name: known.get(j.name, (1.0, 0.0, 0.0, 0.0)) for j in database.joints})
    keys = garment.data.shape_keys.key_blocks
    return {
        "garment": garment.name,
        "frame": frame,
        "joints": {j.name: {"bone": j.bone, "rotation_wxyz": list(rotations[j.name]) if rotations[j.name] else None}
                   for j in database.joints},
        "targets": {t.name: {"joint": t.joint, "distance": float(d), "ratio": float(r)}
                    for t, d, r in zip(database.targets, evaluation.distances, evaluation.ratios)},
        "keys": {t.name: keys[t.name].value for t in database.targets},
        "warnings": runtime.status(garment),
    }


def cmd_render(args):
    import bpy

    scene, garments, (start, end, step) = _open_driven_scene(args)
    if args.skinning_only:
        skinning_only(garments)
    _configure_render(scene, args)
    _ensure_camera_and_light(scene, garments)
    os.makedirs(args.out_dir, exist_ok=True)
    frames = []
    for frame in range(start, end + 1, step):
        path = os.path.join(args.out_dir, f"{args.prefix}{frame:04d}.png")
        _check_writable(path, args.overwrite)
        frames.append((frame, path))
    _simulate_physics(scene, end)
    progress = Progress("render frame", len(frames))
    for done, (frame, path) in enumerate(frames):
        scene.frame_set(frame)
        scene.render.filepath = path
        bpy.ops.render.render(write_still=True)
        progress(done + 1, note=os.path.basename(path))
    if args.mp4:
        _check_writable(args.mp4, args.overwrite)
        encode_mp4([p for _, p in frames], args.mp4, scene.render.fps)
        print(f"wrote {args.mp4}", file=sys.stderr)


def _simulate_physics(scene, end):
    """Cloth needs every frame in order: run the simulation up to ``end`` before rendering."""
    caches = [m.point_cache for o in scene.objects for m in o.modifiers if m.type in {"CLOTH", "SOFT_BODY"}]
    if not caches:
        return
    start = min(c.frame_start for c in caches)
    progress = Progress("simulate frame", end - start + 1)
    for done, frame in enumerate(range(start, end + 1)):
        scene.frame_set(frame)
        progress(done + 1)


def skinning_only(garments):
    """Skinning alone, for comparison: live driving off, every target at 0 and the body guard
    off (what the garment does without this add-on)."""
    for garment in garments:
        settings = garment.kimono
        settings.enabled = settings.guard_in_viewport = settings.guard_in_render = False
        for target in settings.targets:
            garment.data.shape_keys.key_blocks[target.name].value = 0.0


def set_engine(scene, name):
    from kimono_addon.blender import compat

    identifier = compat.set_engine(scene, name)
    if identifier is None:
        raise CliError(f"render engine {name} is not available in this Blender")
    return identifier


def _configure_render(scene, args):
    set_engine(scene, args.engine)
    scene.render.resolution_x, scene.render.resolution_y = args.resolution
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.film_transparent = False
    if args.engine == "CYCLES":
        scene.cycles.device = "CPU"
        scene.cycles.samples = args.samples
        scene.cycles.use_denoising = args.samples < 64 and _denoiser_available()
        scene.cycles.max_bounces = 4
    elif args.engine == "EEVEE":
        scene.eevee.taa_render_samples = args.samples


def _denoiser_available():
    import bpy

    return bool(getattr(bpy.app.build_options, "openimagedenoise", False))


def add_framing_camera(scene, objects, name="KimonoCamera", offset=(0.35, -1.9, 0.15)):
    """A 50 mm camera looking at the objects' bounding box from ``offset`` (in box diagonals)."""
    import bpy
    from mathutils import Vector

    corners = [obj.matrix_world @ Vector(c) for obj in objects for c in obj.bound_box]
    low = Vector([min(c[i] for c in corners) for i in range(3)])
    high = Vector([max(c[i] for c in corners) for i in range(3)])
    centre, size = (low + high) / 2, max((high - low).length, 0.1)
    camera = bpy.data.objects.new(name, bpy.data.cameras.new(name))
    scene.collection.objects.link(camera)
    camera.data.lens = 50
    camera.location = centre + Vector(offset) * size
    camera.rotation_euler = (centre - camera.location).to_track_quat("-Z", "Y").to_euler()
    scene.camera = camera
    return camera


def _ensure_camera_and_light(scene, garments):
    """A scene without a camera gets one framing the garments from the front, and a light."""
    import bpy

    if scene.camera is None:
        add_framing_camera(scene, garments)
    if not any(o.type == "LIGHT" for o in scene.objects):
        light = bpy.data.objects.new("KimonoLight", bpy.data.lights.new("KimonoLight", "SUN"))
        light.data.energy = 3.0
        light.rotation_euler = (math.radians(50), math.radians(10), math.radians(30))
        scene.collection.objects.link(light)
    if scene.world is None:
        set_world_color(scene, (0.05, 0.05, 0.06), "KimonoWorld")


def set_world_color(scene, color, name="KimonoWorld"):
    """Give ``scene`` a plain background of ``color`` (made if it has no world), the same in
    every Blender: 4.x renders a world without nodes in its colour, but 5.0 gives every world a
    Background node of its own default grey, so the colour goes on that node too."""
    import bpy

    world = scene.world or bpy.data.worlds.new(name)
    scene.world = world
    world.color = color  # Workbench and the viewport read this
    if world.node_tree is None:
        world.use_nodes = True  # 4.x; in 5.0 every world already has its nodes
    background = next(n for n in world.node_tree.nodes if n.type == "BACKGROUND")
    background.inputs["Color"].default_value = (*color, 1.0)
    return world


def encode_mp4(frame_paths, out_path, fps):
    """Join PNG frames into an H.264 MP4 with Blender's own sequencer and FFmpeg."""
    import bpy

    from kimono_addon.blender import compat

    scene = bpy.data.scenes.new("KimonoEncode")
    try:
        scene.render.fps = fps
        editor = scene.sequence_editor_create()
        strip = compat.sequencer_strips(editor).new_image("frames", frame_paths[0], channel=1, frame_start=1)
        for path in frame_paths[1:]:
            strip.elements.append(os.path.basename(path))
        image = bpy.data.images.load(frame_paths[0])
        scene.render.resolution_x, scene.render.resolution_y = image.size
        bpy.data.images.remove(image)
        scene.frame_start, scene.frame_end = 1, len(frame_paths)
        settings = scene.render.image_settings
        compat.set_video_output(settings)
        scene.render.ffmpeg.format = "MPEG4"
        scene.render.ffmpeg.codec = "H264"
        scene.render.ffmpeg.constant_rate_factor = "HIGH"
        scene.render.filepath = os.path.abspath(out_path)
        scene.render.use_file_extension = False
        bpy.ops.render.render(animation=True, scene=scene.name)
    finally:
        bpy.data.scenes.remove(scene)


def cmd_bake(args):
    import bpy

    from kimono_addon.blender import baking

    scene, garments, (start, end, step) = _open_driven_scene(args)
    out = args.out or bpy.data.filepath
    if out == bpy.data.filepath and not args.overwrite:
        raise CliError("give --out for the baked file, or --overwrite to bake into the open file")
    _check_writable(out, args.overwrite)
    for garment in garments:
        count = baking.bake(bpy.context, garment, start, end, step, progress=Progress(f"bake {garment.name}", end - start + 1))
        print(f"baked {count} frames of {garment.name!r}", file=sys.stderr)
    bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(out))
    print(f"wrote {out}")


# ---------------------------------------------------------------------------------------------


def _resolution(text):
    try:
        width, height = (int(v) for v in text.lower().split("x"))
        if width < 4 or height < 4:
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(f"resolution must look like 640x480, got {text!r}") from None
    return width, height


def _parser():
    parser = argparse.ArgumentParser(prog="kimono_cli.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)

    build = commands.add_parser("build", help="make a driven scene from a garment, a manifest and an armature")
    build.add_argument("--garment", required=True, help="garment OBJ (unskinned), or a mesh object in the --armature .blend")
    build.add_argument("--manifest", required=True, help="target manifest (JSON)")
    build.add_argument("--armature", required=True, help="a BVH clip (imported with its motion) or a .blend with the armature")
    build.add_argument("--armature-object", help="which armature of the .blend, if it has several")
    build.add_argument("--out", required=True, help="the .blend to write")
    build.set_defaults(handler=cmd_build)

    def scene_arguments(sub):
        sub.add_argument("blend", nargs="?", help="the scene (.blend); omit when Blender opened it already")
        sub.add_argument("--garment", help="only this garment (default: every driven garment)")
        sub.add_argument("--bvh", help="a BVH clip to drive the armature with (imported with Blender's BVH importer), retargeted")
        sub.add_argument("--source-armature", help="an armature to drive the armature with, retargeted: NAME in the scene or FILE.blend:NAME")
        sub.add_argument("--kinect", help="a Kinect v2 table (CSV of joint positions per timestamp) to drive the armature with")
        sub.add_argument("--kinect-rest-frame", type=int, default=0,
                         help="with --kinect orientations: the table's frame (at the scene's rate) whose twist counts as rest")
        sub.add_argument("--retarget-mode", choices=["bake", "live"], default="bake",
                         help="bake the retargeted motion to an action (default) or keep it live with constraints")
        sub.add_argument("--frames", help="frame range A:B (default: the scene's)")
        sub.add_argument("--overwrite", action="store_true", help="replace existing output files")
        sub.add_argument("--bvh-scale", type=float, default=1.0, help="scale applied to BVH clips (CMU clips: 0.056 for metres)")

    build.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    build.add_argument("--auto-regions", action="store_true",
                       help="where joint regions overlap, split them anew by leave-one-out (see README, Fidelity; "
                            "before --auto-thresholds and --auto-powers, which score within the regions)")
    build.add_argument("--auto-thresholds", action="store_true",
                       help="set each joint's threshold to the one with the least leave-one-out error (see README, Fidelity)")
    build.add_argument("--auto-powers", action="store_true",
                       help="set each joint's power of mode fitted to the one with the least leave-one-out error "
                            "(after --auto-thresholds; the mode is not changed)")
    build.add_argument("--bvh-scale", type=float, default=1.0, help="scale applied to a BVH armature")
    build.add_argument("--body-guard", metavar="BODY",
                       help="keep the garment outside this mesh (in the --armature .blend): the body guard, "
                            "as the tab's Body Guard with its defaults")
    build.add_argument("--body-guard-regions-only", action="store_true",
                       help="with --body-guard: guard the joints' regions only, leaving the rest (the skirt) to the "
                            "skinning (see README, Fidelity)")

    evaluate = commands.add_parser("evaluate", help="write per-frame rotations, distances, ratios and key values (JSON lines)")
    scene_arguments(evaluate)
    evaluate.add_argument("--out", help="JSON-lines file (default: standard output)")
    evaluate.set_defaults(handler=cmd_evaluate)

    render = commands.add_parser("render", help="render PNG frames and optionally an MP4")
    scene_arguments(render)
    render.add_argument("--out-dir", required=True, help="folder for the PNG frames")
    render.add_argument("--prefix", default="frame_", help="file name prefix of the frames")
    render.add_argument("--mp4", help="also write this MP4")
    render.add_argument("--engine", choices=["CYCLES", "WORKBENCH", "EEVEE"], default="CYCLES")
    render.add_argument("--resolution", type=_resolution, default=(640, 480), help="WIDTHxHEIGHT (default 640x480)")
    render.add_argument("--samples", type=int, default=16, help="samples per pixel (Cycles, EEVEE)")
    render.add_argument("--skinning-only", action="store_true", help="render with the targets and the body guard off, for comparison")
    render.set_defaults(handler=cmd_render)

    bake = commands.add_parser("bake", help="keyframe the ratios so the file plays without the add-on")
    scene_arguments(bake)
    bake.add_argument("--out", help="the baked .blend to write")
    bake.set_defaults(handler=cmd_bake)
    return parser


def exit_process(code):
    """End the process. With the bpy wheel, skip Python's own shutdown: the 4.2 wheel crashes and
    the 4.5 wheel can hang in it once add-on classes or handlers were registered, after our work
    is done and written. Inside Blender, leave exiting to Blender."""
    import bpy

    sys.stdout.flush()
    sys.stderr.flush()
    if not bpy.app.binary_path:
        os._exit(code)
    if code:
        sys.exit(code)


if __name__ == "__main__":
    exit_process(main())
