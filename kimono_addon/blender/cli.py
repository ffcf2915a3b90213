"""The command line: build a driven scene, evaluate, render and bake, make and export examples,
and get a scene onto a render farm.

Registered with Blender as the extension's command line, so wherever the extension is
installed:

    blender -c kimono COMMAND ARGS

and with the bpy wheel (or ``blender --background --python``) through ``scripts/kimono_cli.py``,
which calls ``main`` here. Bad input is one line on stderr and exit status 2. ``--help`` lists
the commands (from the parser itself, so the list cannot drift), ``COMMAND --help`` their
options.
"""
import argparse
import os
import sys

import bpy

from . import console, interrupts, scene_data
from . import garment as garment_model
from .guard import body_guard
from .pipeline import PipelineError, errors
from .pipeline import bake as bake_step
from .pipeline import build as build_step
from .pipeline import evaluate as evaluate_step
from .pipeline import examples as examples_step
from .pipeline import farm as farm_step
from .pipeline import gltf as gltf_step
from .pipeline import render as render_step
from .pipeline import scene as scene_step
from .pipeline.motion import MotionSource, apply_motion
from .process import exit_process  # noqa: F401  (the command line's end: scripts/kimono_cli.py)

COMMAND = "kimono"  # blender -c kimono ...


def main(argv, prog="kimono"):
    """Run one command; its exit status (0, 2 after a one-line error on stderr, 130 when stopped
    with Ctrl-C: what was finished is kept, nothing is left half-written)."""
    args = parser(prog).parse_args(argv)
    try:
        with console.quiet(not args.verbose), interrupts.watch():
            scene_step.ensure_registered()
            return args.handler(args) or 0
    except PipelineError as error:
        return _refused(prog, error)
    except OSError as error:  # a file the input names that cannot be read or written
        return _refused(prog, errors.os_error_line(error))
    except UnicodeError as error:  # a name that is not valid text (a lone surrogate)
        return _refused(prog, f"a name or path is not valid text ({error.reason})")
    except RecursionError:
        return _refused(prog, "an input is nested too deeply to read")
    except RuntimeError as error:
        if not errors.is_blender_report(error):
            raise
        return _refused(prog, errors.blender_report(error))
    except KeyboardInterrupt:  # interrupts.Interrupted too
        print(f"{prog}: stopped", file=sys.stderr)
        return 130


def _refused(prog, message):
    # One line whatever the message holds: a bad input is one line on stderr and exit status 2.
    line = " ".join(str(message).split())
    print(f"{prog}: error: {line}", file=sys.stderr)
    return 2


def own_arguments(argv):
    """The command's arguments in ``sys.argv``: after '--' inside Blender, argv[1:] with the wheel."""
    if "--" in argv:
        return argv[argv.index("--") + 1:]
    return argv[1:]


def _execute(argv):
    # Blender's entry for ``blender -c kimono ...``: the arguments after the command's name.
    try:
        return main(list(argv), prog=f"blender -c {COMMAND}")
    except SystemExit as done:  # argparse's --help and usage errors
        return done.code if isinstance(done.code, int) else 2


def _open_driven_scene(args):
    """What evaluate, render and bake start from: the scene, its garments (following the motion
    source if one is given) and the frame range."""
    scene_step.open_blend(args.blend)
    garments = scene_step.driven_garments(args.garment)
    motion = MotionSource(bvh=args.bvh, source_armature=args.source_armature, kinect=args.kinect, fbx=args.fbx,
                          bvh_scale=args.bvh_scale, kinect_rest_frame=args.kinect_rest_frame, mode=args.retarget_mode,
                          bone_map=args.bone_map)
    apply_motion(motion, garments, args.frames)
    scene = bpy.context.scene
    frames = scene_step.frame_range(args.frames, scene)
    if frames[0] < scene.frame_start or frames[1] > scene.frame_end:
        print(f"warning: --frames {args.frames} goes beyond the scene's frames {scene.frame_start}-{scene.frame_end}: "
              "the motion holds its first or last pose there", file=sys.stderr)
    return scene, garments, frames


def cmd_build(args):
    build_step.build(args.garment, args.manifest, args.armature, args.out, armature_object=args.armature_object,
                     bvh_scale=args.bvh_scale, overwrite=args.overwrite, auto_regions=args.auto_regions,
                     auto_thresholds=args.auto_thresholds, auto_powers=args.auto_powers, body_guard=args.body_guard,
                     body_guard_regions_only=args.body_guard_regions_only,
                     body_guard_viewport=args.body_guard_viewport, body_guard_render=args.body_guard_render)


def cmd_evaluate(args):
    if args.out:
        scene_step.check_writable(args.out, args.overwrite)
    scene, garments, (start, end, step) = _open_driven_scene(args)
    if not args.out:
        evaluate_step.evaluate(scene, garments, start, end, step, sys.stdout)
        return
    with scene_step.written_whole(args.out) as temporary, open(temporary, "w") as out:
        evaluate_step.evaluate(scene, garments, start, end, step, out)
    print(f"wrote {args.out}: {len(range(start, end + 1, step))} frames of {', '.join(repr(g.name) for g in garments)}")


def cmd_render(args):
    if args.mp4:
        scene_step.check_writable(args.mp4, args.overwrite)
        if args.resolution[0] % 2 or args.resolution[1] % 2:  # H.264 takes even sides only: say so before rendering
            raise PipelineError(f"--mp4 needs even sides, not --resolution {args.resolution[0]}x{args.resolution[1]}")
    scene, garments, frames = _open_driven_scene(args)
    if args.skinning_only:
        render_step.skinning_only(garments)
    render_step.configure(scene, args.engine, args.resolution, args.samples)
    render_step.render_frames(scene, garments, frames, args.out_dir, args.prefix, args.overwrite, args.mp4)


def _motion_given(args):
    return any((args.bvh, args.fbx, args.source_armature, args.kinect))


def _animated(obj):
    """Whether ``obj`` moves over the frames by itself: an action, NLA strips, drivers or
    constraints on its bones (a live retarget)."""
    data = obj.animation_data
    if data is not None and (data.action is not None or len(data.nla_tracks) or len(data.drivers)):
        return True
    return obj.pose is not None and any(len(bone.constraints) for bone in obj.pose.bones)


def cmd_bake(args):
    if args.out:
        scene_step.check_writable(args.out, args.overwrite)
    _, garments, frames = _open_driven_scene(args)
    rigs = {m.object for m in map(scene_data.armature_modifier, garments) if m is not None}
    if not _motion_given(args) and rigs and not any(_animated(rig) for rig in rigs):
        raise PipelineError("the armature has no animation, so every baked frame would be the same: give a motion "
                            "(--bvh CLIP.bvh, --fbx, --source-armature or --kinect) or animate the armature first")
    bake_step.bake_scene(garments, frames, args.out, args.overwrite)


def cmd_export_gltf(args):
    scene_step.check_writable(args.out, args.overwrite)
    scene, garments, frames = _open_driven_scene(args)
    if len(garments) != 1:
        raise PipelineError("choose the garment with --garment (the scene has several)")
    gltf_step.export_gltf(scene, garments[0], frames, args.out, args.overwrite)


def cmd_check_farm(args):
    scene_step.open_blend(args.blend)
    return 0 if farm_step.report(farm_step.check()) else 1


def cmd_farm_prepare(args):
    scene_step.check_writable(args.out, args.overwrite)
    farm_step.check_settings(args.resolution, args.samples, args.frames)
    scene, garments, frames = _open_driven_scene(args)
    farm_step.prepare(scene, garments, frames, args.out, args.drive, args.engine, args.resolution, args.samples,
                      args.overwrite)


def cmd_assemble(args):
    farm_step.assemble(args.frames_dir, args.mp4, args.sheet, args.fps, args.prefix, args.overwrite)


def cmd_simulate(args):
    scene_step.open_blend(args.blend)
    garment = examples_step.garment_with_joints(args.garment)
    given = [k for k in ("angles", "grid", "current", "pose_frames") if getattr(args, k)]
    if len(given) != 1:
        raise PipelineError("give one of --angles, --grid, --current, --pose-frames")
    kind = {"angles": "ANGLES", "grid": "GRID", "current": "CURRENT", "pose_frames": "FRAMES"}[given[0]]
    request = {"kind": kind, "axis": args.axis, "angles": args.angles or "", "grid_step": args.grid or 30.0,
               "max_swing": args.max_swing, "twists": args.twists}
    if kind == "FRAMES":
        request["frames"] = scene_step.frame_range(args.pose_frames, bpy.context.scene)
    if not args.margin >= 0.0:
        raise PipelineError(f"--margin must be 0 or more metres, not {args.margin:g}")
    in_place = os.path.abspath(args.out) == os.path.abspath(args.blend)
    if in_place and not args.overwrite:
        raise PipelineError(f"--out {args.out} is the input scene: pass --overwrite to add the examples to it in place "
                            "(as a rerun that goes on after Ctrl-C does), or give another --out")
    scene_step.check_writable(args.out, args.overwrite)
    try:
        made = examples_step.simulate_examples(garment, args.joint, request, args.body, args.pin, args.quality,
                                               args.redo, args.out, args.from_nearest,
                                               None if args.whole_garment else args.margin, args.close_contact)
    except KeyboardInterrupt:
        print(f"stopped: the examples made so far are in {args.out}; to go on, run the same command on it: "
              f"simulate {args.out} ... --out {args.out} --overwrite", file=sys.stderr)
        return 130
    if not made:
        examples_step.save(args.out)
    print(f"wrote {args.out}: {len(made)} examples simulated for {args.joint} of {garment.name!r}")


def cmd_export_database(args):
    scene_step.open_blend(args.blend)
    garment = scene_step.driven_garments(args.garment)
    if len(garment) != 1:
        raise PipelineError("choose the garment with --garment (the scene has several with examples)")
    path = examples_step.export_database(garment[0], args.out, args.space, args.overwrite)
    print(f"wrote {path}: {len(garment_model.targets_of(garment[0]))} examples of {garment[0].name!r} ({args.space})")


def _resolution(text):
    try:
        width, height = (int(v) for v in text.lower().split("x"))
        if width < 4 or height < 4:
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(f"resolution must look like 640x480, got {text!r}") from None
    return width, height


def _scene_arguments(sub):
    sub.add_argument("blend", nargs="?", help="the scene (.blend); omit when Blender opened it already")
    sub.add_argument("--garment", help="only this garment (default: every driven garment)")
    sub.add_argument("--bvh", help="a BVH clip to drive the armature with (imported with Blender's BVH importer), retargeted")
    sub.add_argument("--source-armature",
                     help="an armature to drive the armature with, retargeted: NAME in the scene or FILE.blend:NAME")
    sub.add_argument("--fbx", help="an FBX clip (Mixamo's download format) to drive the armature with (imported with "
                                   "Blender's FBX importer), retargeted")
    sub.add_argument("--bone-map", help="a bone map file (JSON: the tab's Export Bone Map) pairing the motion's bones "
                                        "with the armature's, instead of the presets' detection")
    sub.add_argument("--kinect", help="a Kinect v2 table (CSV of joint positions per timestamp) to drive the armature with")
    sub.add_argument("--kinect-rest-frame", type=int, default=0,
                     help="with --kinect orientations: the table's frame (at the scene's rate) whose twist counts as rest")
    sub.add_argument("--retarget-mode", choices=["bake", "live"], default="bake",
                     help="bake the retargeted motion to an action (default) or keep it live with constraints")
    sub.add_argument("--frames", metavar="A:B[:STEP]", help="frames A to B, every STEP-th (default: the scene's range)")
    sub.add_argument("--overwrite", action="store_true", help="replace existing output files")
    sub.add_argument("--bvh-scale", type=float, metavar="METRES_PER_UNIT",
                     help="the BVH clip's unit in metres (default: found from its skeleton's height; the motion's "
                          "rotations do not depend on it, see docs/retargeting.md)")


class _HelpWithDefaults(argparse.RawDescriptionHelpFormatter):
    """Every option's help ends with its default, unless the help says it already or there is none."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if "default" in text or default in (None, False, [], argparse.SUPPRESS) or not action.option_strings:
            return text
        if isinstance(default, tuple) and len(default) == 2:  # a resolution
            default = f"{default[0]}x{default[1]}"
        elif isinstance(default, float):
            default = f"{default:g}"
        return f"{text} (default {default})" if text else f"default {default}"


def parser(prog="kimono"):
    top = argparse.ArgumentParser(prog=prog, description="Kimono shape keys: shape keys of a garment driven by the "
                                  "pose of its armature, from the command line.", formatter_class=_HelpWithDefaults,
                                  epilog="COMMAND --help lists a command's options. See docs/cli.md.")
    commands = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add = commands.add_parser

    def add_command(*args, **kwargs):
        command = _add(*args, formatter_class=_HelpWithDefaults, **kwargs)
        command.add_argument("--verbose", action="store_true",
                             help="show what Blender itself prints (its errors are shown in any case)")
        return command

    commands.add_parser = add_command

    build = commands.add_parser("build", help="make a driven scene from a garment, a manifest and an armature")
    build.add_argument("--garment", required=True, help="garment OBJ (unskinned), or a mesh object in the --armature .blend")
    build.add_argument("--manifest", required=True, help="target manifest (JSON)")
    build.add_argument("--armature", required=True, help="a BVH clip (imported with its motion) or a .blend with the armature")
    build.add_argument("--armature-object", help="which armature of the .blend, if it has several")
    build.add_argument("--out", required=True, help="the .blend to write")
    build.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    build.add_argument("--auto-regions", action="store_true",
                       help="where joint regions overlap, split them anew by leave-one-out (see docs/fidelity.md; "
                            "before --auto-thresholds and --auto-powers, which score within the regions)")
    build.add_argument("--auto-thresholds", action="store_true",
                       help="set each joint's threshold to the one with the least leave-one-out error (see docs/fidelity.md)")
    build.add_argument("--auto-powers", action="store_true",
                       help="set each joint's power of mode fitted to the one with the least leave-one-out error "
                            "(after --auto-thresholds; the mode is not changed)")
    build.add_argument("--bvh-scale", type=float, metavar="METRES_PER_UNIT",
                       help="a BVH --armature's unit in metres (default: found from its skeleton's height)")
    build.add_argument("--body-guard", metavar="BODY",
                       help="keep the garment outside this mesh (in the --armature .blend): the body guard, "
                            "as the tab's Body Guard with its defaults")
    build.add_argument("--body-guard-regions-only", action="store_true",
                       help="with --body-guard: guard the joints' regions only, leaving the rest (the skirt) to the "
                            "skinning (see docs/fidelity.md)")
    ways = [way.lower() for way in body_guard.WAYS]
    build.add_argument("--body-guard-viewport", choices=ways,
                       help="with --body-guard: the guard evaluated in the viewport and in playback "
                            f"(default {body_guard.VIEWPORT.lower()}; fast: the body searched part by part)")
    build.add_argument("--body-guard-render", choices=ways,
                       help=f"with --body-guard: the guard applied in renders, also on a farm (default "
                            f"{body_guard.RENDER.lower()})")
    build.set_defaults(handler=cmd_build)

    evaluate = commands.add_parser("evaluate", help="write per-frame rotations, distances, ratios and key values (JSON lines)")
    _scene_arguments(evaluate)
    evaluate.add_argument("--out", help="JSON-lines file (default: standard output)")
    evaluate.set_defaults(handler=cmd_evaluate)

    render = commands.add_parser("render", help="render PNG frames and optionally an MP4")
    _scene_arguments(render)
    render.add_argument("--out-dir", required=True, help="folder for the PNG frames")
    render.add_argument("--prefix", default="frame_", help="file name prefix of the frames")
    render.add_argument("--mp4", help="also write this MP4")
    render.add_argument("--engine", choices=list(render_step.ENGINES), default="CYCLES",
                        help="the render engine: Cycles on the CPU, EEVEE or Workbench")
    render.add_argument("--resolution", type=_resolution, default=(640, 480), help="WIDTHxHEIGHT")
    render.add_argument("--samples", type=int, default=16, help="samples per pixel (Cycles, EEVEE)")
    render.add_argument("--skinning-only", action="store_true",
                        help="render with the targets and the body guard off, for comparison")
    render.set_defaults(handler=cmd_render)

    simulate = commands.add_parser("simulate", help="make a joint's examples with Blender's cloth (see docs/examples.md)")
    simulate.add_argument("blend", help="the scene (.blend) with the garment, its joints, armature and body")
    simulate.add_argument("--garment", help="the garment (default: the scene's only mesh with kimono joints)")
    simulate.add_argument("--joint", required=True, help="the joint whose examples to make")
    simulate.add_argument("--angles", help="poses: degrees about --axis, e.g. 20,40,60")
    simulate.add_argument("--axis", default="X", choices=["X", "Y", "Z"], help="with --angles: the bone's local axis")
    simulate.add_argument("--grid", type=float, metavar="STEP",
                          help="poses: bone directions every STEP degrees up to --max-swing, with --twists")
    simulate.add_argument("--max-swing", type=float, default=120.0, help="with --grid: the largest swing in degrees")
    simulate.add_argument("--twists", default="0", help="with --grid: twists about the bone in degrees, e.g. -30,0,30")
    simulate.add_argument("--current", action="store_true", help="poses: the joint's pose in the file as saved")
    simulate.add_argument("--pose-frames", metavar="A:B[:STEP]", help="poses: the joint's pose at these frames")
    simulate.add_argument("--body", required=True, help="the body mesh the cloth collides with")
    simulate.add_argument("--pin", action="append", default=[], metavar="GROUP",
                          help="a vertex group held in place (collar, obi); repeat for more")
    simulate.add_argument("--quality", choices=["draft", "final"], default="draft",
                          help="draft (about 2.5x faster, for trying poses) or final (what a database ships)")
    simulate.add_argument("--redo", action="store_true", help="simulate again the poses that have an example already")
    simulate.add_argument("--from-nearest", action="store_true",
                          help="start each simulation from the joint's nearest example instead of the rest drape")
    simulate.add_argument("--margin", type=float, default=examples_step.MARGIN, metavar="METRES",
                          help="the cloth is the joint's region and this much of the garment around it")
    simulate.add_argument("--whole-garment", action="store_true",
                          help="simulate the whole garment as cloth, not the joint's region and --margin")
    simulate.add_argument("--close-contact", action="store_true",
                          help="the body's collision 1 mm thin with a light grip, for poses with an arm hanging "
                               "by the torso, so the cloth can pass between them (default: off, 6 mm)")
    simulate.add_argument("--out", required=True, help="the .blend to write (saved after every example)")
    simulate.add_argument("--overwrite", action="store_true",
                          help="replace an existing --out file; with --out the input scene itself, add to it in place")
    simulate.set_defaults(handler=cmd_simulate)

    export_db = commands.add_parser("export-database", help="write a garment's examples as a delivery (manifest + OBJ)")
    export_db.add_argument("blend", help="the scene (.blend)")
    export_db.add_argument("--garment", help="the garment (default: the scene's only driven garment)")
    export_db.add_argument("--out", required=True, help="a new or empty folder for manifest.json and targets/")
    export_db.add_argument("--space", choices=["posed", "rest"], default="posed",
                           help="shapes as the garment hangs at each pose (default) or in rest space")
    export_db.add_argument("--overwrite", action="store_true",
                           help="replace the delivery's own files in a folder that has them (manifest.json and the "
                                "files it names in targets/ and regions/); nothing else in the folder is touched")
    export_db.set_defaults(handler=cmd_export_database)

    bake = commands.add_parser("bake", help="keyframe the ratios so the file plays without the add-on")
    _scene_arguments(bake)
    bake.add_argument("--out", help="the baked .blend to write")
    bake.set_defaults(handler=cmd_bake)

    gltf = commands.add_parser("export-gltf", help="write the garment, armature, body and motion as a binary glTF "
                                                   "with the morph weights sampled and the database in extras")
    _scene_arguments(gltf)
    gltf.add_argument("--out", required=True, help="the .glb to write")
    gltf.set_defaults(handler=cmd_export_gltf)

    check = commands.add_parser("check-farm", help="report what a farm worker without the add-on would render "
                                                   "differently (exit status 1 if anything)")
    check.add_argument("blend", help="the scene (.blend)")
    check.set_defaults(handler=cmd_check_farm)

    prepare = commands.add_parser("farm-prepare", help="make a scene a worker without the add-on renders the same: "
                                                       "motion followed, ratios baked or in drivers, files packed")
    _scene_arguments(prepare)
    prepare.add_argument("--drive", choices=["bake", "drivers"], default="bake",
                         help="keyframe the ratios (default) or compile them into drivers")
    prepare.add_argument("--engine", choices=list(render_step.ENGINES), default="CYCLES",
                         help="the render engine the workers use")
    prepare.add_argument("--resolution", type=_resolution, default=(640, 480), help="WIDTHxHEIGHT, 4 to 16384 a side")
    prepare.add_argument("--samples", type=int, default=16, help="samples per pixel, 1 to 65536 (Cycles, EEVEE)")
    prepare.add_argument("--out", required=True, help="the prepared .blend to write")
    prepare.set_defaults(handler=cmd_farm_prepare)

    assemble = commands.add_parser("assemble", help="join rendered PNG frames into an MP4 and a contact sheet")
    assemble.add_argument("frames_dir", help="the folder of PREFIXNNNN.png frames: every file beginning with PREFIX a "
                                             "frame, no gaps, one size (see docs/farm.md)")
    assemble.add_argument("--prefix", default="frame_", help="file name prefix of the frames")
    assemble.add_argument("--mp4", help="the MP4 to write (the frames' sides must be even)")
    assemble.add_argument("--sheet", help="the contact sheet (PNG) to write; not the --mp4's path")
    assemble.add_argument("--fps", type=float, default=24.0, help="frames per second of the MP4")
    assemble.add_argument("--overwrite", action="store_true", help="replace existing output files")
    assemble.set_defaults(handler=cmd_assemble)
    return top


_handle = None


def register_extra():
    global _handle
    register = getattr(bpy.utils, "register_cli_command", None)
    if register is not None:
        _handle = register(COMMAND, _execute)


def unregister_extra():
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
