"""The sample body with its joints smoothed against the body skinned alone: what a frame of it
costs, and how it holds the arm (the bound of ``kimono_lab.assets.check``).

    python scripts/body_check.py [--frames 48] [--repeats 5] [--out bench/body.json]
    python scripts/body_check.py --obi [--out bench/body_obi.json]

Cost: the sample scene (assets/kimono/base.blend) driven by CMU 01_01 retargeted, each way timed
as ``scene.frame_set(f)`` plus the evaluated object's vertices read back, over the same frames,
interleaved in blocks of 8 with the order rotating, the median of each repeat's median:

- ``armature``: the body and the kimono hidden (the frame without them);
- ``body skinned``: the body shown, its Corrective Smooth off (the body as it was);
- ``body smoothed``: the body as shipped;
- ``kimono``: the kimono shown (skinning only, no shape keys), the body hidden;
- ``fast guard, body skinned`` and ``fast guard, body smoothed``: the kimono with the fast body
  guard (``kimono_addon.blender.guard.parts``), the body hidden (the guard evaluates it).

Bound: the left arm swung down from the T about the body's front-back axis, twisted -30, 0 and
+30 degrees about the bone, the worst of the three, with the smoothing off and on.

Real motion: CMU 01_01 retargeted as the real validation poses are picked from it
(``build_assets.real_rotations``, the four arm bones): how many of its frames the smoothed body
holds (and with ``check.MARGIN`` to spare, as the real validation poses are picked), and how
near each upper arm's direction comes to the reach database's shoulder examples (degrees
between the bone's directions; the nearest example covers the poses the body does not hold),
without its lowest examples (``poses.LOW_EXAMPLES``), and with no direction of its rings left
out.
"""
import argparse
import json
import math
import os
import platform
import statistics
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KIMONO = os.path.join(ROOT, "assets", "kimono")
CLIP = os.path.join(ROOT, "assets", "mocap", "cmu_01_01.bvh")
DOWN = (13, 26, 39, 52, 65, 75, 80, 85, 90)  # degrees below the T
TWISTS = (-30.0, 0.0, 30.0)


def _scene(frames):
    import bpy

    from kimono_addon.blender.pipeline import motion, scene

    scene.ensure_registered()
    bpy.ops.wm.open_mainfile(filepath=os.path.join(KIMONO, "base.blend"))
    garment, arm = bpy.data.objects["Kimono"], bpy.data.objects["Armature"]
    garment.kimono.armature = arm
    motion.retarget_bvh(CLIP, None, [garment])
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, frames
    return bpy.data.objects["Body"], garment, arm


def cost(frames, repeats, block=8):
    """Median ms a frame of each way (module docstring), with each repeat's median."""
    import bpy

    from kimono_addon.blender.guard import parts
    from kimono_lab.assets import body as bodylib

    body, garment, _ = _scene(frames)
    smooth = body.modifiers[bodylib.SMOOTH]
    guard = parts.add_parts_guard(garment, body)
    ways = {"armature": (None, False, False, False), "body skinned": (body, True, False, False),
            "body smoothed": (body, True, True, False), "kimono": (garment, False, True, False),
            "fast guard, body skinned": (garment, False, False, True),
            "fast guard, body smoothed": (garment, False, True, True)}
    scene = bpy.context.scene
    times = {way: [[] for _ in range(repeats)] for way in ways}

    def run(way, frame_list):
        shown, body_shown, smoothed, guarded = ways[way]
        body.hide_viewport = not body_shown
        garment.hide_viewport = shown is not garment
        smooth.show_viewport = smoothed
        guard.show_viewport = guarded
        bpy.context.view_layer.update()
        depsgraph = bpy.context.evaluated_depsgraph_get()
        scene.frame_set(frame_list[0] - 1 if frame_list[0] > 1 else frames)  # warm: relations
        out = []
        for frame in frame_list:
            start = time.perf_counter()
            scene.frame_set(frame)
            if shown is not None:
                mesh = shown.evaluated_get(depsgraph).data
                mesh.vertices.foreach_get("co", np.empty(len(mesh.vertices) * 3))
            out.append(time.perf_counter() - start)
        return out

    labels, turn = list(ways), 0
    for repeat in range(repeats):
        for first in range(1, frames + 1, block):
            frame_list = list(range(first, min(frames, first + block - 1) + 1))
            for way in labels[turn % len(labels):] + labels[:turn % len(labels)]:
                times[way][repeat].extend(run(way, frame_list))
            turn += 1
    medians = {way: [statistics.median(t) * 1000 for t in per_repeat] for way, per_repeat in times.items()}
    return {way: dict(ms=round(statistics.median(m), 2), repeats=[round(x, 2) for x in m]) for way, m in medians.items()}


def bound():
    """The bound's figures of the left arm at each of DOWN, the worst over TWISTS, smoothing off and on."""
    import bpy
    from mathutils import Quaternion

    from kimono_lab.assets import body as bodylib
    from kimono_lab.assets import check, poses

    bpy.ops.wm.open_mainfile(filepath=os.path.join(KIMONO, "base.blend"))
    body, arm = bpy.data.objects["Body"], bpy.data.objects["Armature"]
    measure = check.BodyBound(body, arm)
    out = {}
    for smoothed in (False, True):
        body.modifiers[bodylib.SMOOTH].show_viewport = smoothed
        rows = {}
        for down in DOWN:
            swing = poses._local(arm, "LeftArm", Quaternion((0.0, 1.0, 0.0), math.radians(down)))
            figures = [measure.measure({"LeftArm": tuple(swing @ Quaternion((0.0, 1.0, 0.0), math.radians(t)))})["Left"]
                       for t in TWISTS]
            rows[str(down)] = dict(stretch=round(max(f["stretch"] for f in figures), 3),
                                   stretch_p999=round(max(f["stretch_p999"] for f in figures), 3),
                                   inside=max(f["inside"] for f in figures),
                                   depth_mm=round(1000 * max(f["depth"] for f in figures), 1),
                                   held=not any(check.bound_breaks({"Left": f}) for f in figures))
        out["smoothed" if smoothed else "skinned"] = rows
    body.modifiers[bodylib.SMOOTH].show_viewport = True
    out["arm_vertices"] = {side: len(part["arm"]) for side, part in measure.sides.items()}
    out["shoulder_edges"] = {side: len(part["near"]) for side, part in measure.sides.items()}
    # What the reach plan leaves out near its edges, as the smoothed body holds it.
    from kimono_addon.core import example_poses

    left_out = {"elbow folded into the chest (flexion 150, azimuth 80)":
                {"LeftForeArm": tuple(example_poses.from_swing_twist(150.0, 80.0))},
                "the arm hanging straight down": {"LeftArm": tuple(poses._local(
                    arm, "LeftArm", Quaternion((0.0, 1.0, 0.0), math.radians(90.0))))}}
    out["left_out"] = {name: {k: round(v, 4) if isinstance(v, float) else v for k, v in measure.measure(pose)["Left"].items()}
                       for name, pose in left_out.items()}
    return out


def real_motion():
    """The clip's frames the body holds, and the upper arms' coverage by the reach plan."""
    import bpy
    from mathutils import Quaternion, Vector

    from kimono_addon.core import coverage, example_poses
    from kimono_lab import build_assets
    from kimono_lab.assets import check, poses

    frames, rotations = build_assets.real_rotations()
    body, arm = bpy.data.objects["Body"], bpy.data.objects["Armature"]
    measure = check.BodyBound(body, arm)
    figures = [measure.measure({b: rotations[b][i] for b in poses.REAL_BONES}) for i in range(len(frames))]
    held = [not check.bound_breaks(f) for f in figures]
    spared = [not check.bound_breaks(f, check.MARGIN) for f in figures]
    centre = poses._shortest((0, 1, 0), (0, 0, -1))
    every = poses.low_directions() + [centre @ (Quaternion(q) @ Vector((0, 1, 0)))
                                      for q in example_poses.swing_grid(poses.REACH_STEP, 180.0)]
    out = dict(frames=len(frames), held=int(sum(held)), held_with_margin=int(sum(spared)))
    for side in ("Left", "Right"):
        bone = arm.data.bones[side + "Arm"]
        rest = (bone.matrix_local.to_3x3() @ Vector((0, 1, 0))).normalized()
        unfiltered = [tuple(poses._local(arm, side + "Arm", poses._shortest(
            rest, d if side == "Left" else Vector((-d.x, d.y, d.z))))) for d in every]
        plan = poses.reach_shoulder(arm, side)
        for name, examples in (("plan", plan), ("plan without its lowest examples", plan[len(poses.LOW_EXAMPLES):]),
                               ("every direction", unfiltered)):
            degrees, _ = coverage.nearest(rotations[side + "Arm"], examples)
            out[f"{side} arm, {name}"] = dict(examples=len(examples), within_15=round(float(np.mean(degrees <= 15.0)), 3),
                                              median=round(float(np.median(degrees)), 1),
                                              p95=round(float(np.percentile(degrees, 95)), 1))
    return out


OBI_DOWN = (5.0, 10.0, 15.0, 20.0, 22.5, 25.0, 30.0)  # degrees from hanging straight down
OBI_AZIMUTHS = (0.0, 30.0, 60.0, 90.0, -30.0, -60.0, -90.0)  # about it, from straight out towards the front


def obi():
    """How deep the left arm, hanging at each of OBI_DOWN degrees from straight down in each of
    OBI_AZIMUTHS, is in the kimono's pinned part (the obi and the collar: the skinned garment's
    Pin vertices inside the posed body, deepest, mm), and how much of CMU 01_01 the upper arm
    spends that near hanging (its direction's degrees from straight down, each side)."""
    import bpy
    from mathutils import Quaternion, Vector

    from kimono_addon.blender import posing, scene_data
    from kimono_lab import build_assets, fidelity_motion
    from kimono_lab.assets import poses

    bpy.ops.wm.open_mainfile(filepath=os.path.join(KIMONO, "base.blend"))
    body, arm, kimono = bpy.data.objects["Body"], bpy.data.objects["Armature"], bpy.data.objects["Kimono"]
    pinned = scene_data.group_weights(kimono, ["Pin"])[:, 0] > 0
    bone = arm.data.bones["LeftArm"]
    rest = (bone.matrix_local.to_3x3() @ Vector((0, 1, 0))).normalized()
    depth = {}
    for down in OBI_DOWN:
        for azimuth in OBI_AZIMUTHS:
            direction = poses.hanging_direction(down, azimuth)
            with posing.rest_pose(arm) as bones:
                bones["LeftArm"].rotation_quaternion = poses._local(arm, "LeftArm", poses._shortest(rest, direction))
                bpy.context.view_layer.update()
                depsgraph = bpy.context.evaluated_depsgraph_get()
                tree = fidelity_motion.body_surface(body, depsgraph)
                co = scene_data.vertex_positions(kimono.evaluated_get(depsgraph).data)
            deepest = max(0.0, -float(fidelity_motion.signed_depths(tree, co[pinned]).min()))
            depth.setdefault(str(down), {})[str(azimuth)] = round(1000 * deepest, 1)
    _, rotations = build_assets.real_rotations()
    arm = bpy.data.objects["Armature"]
    hanging = {}
    for side in ("Left", "Right"):
        matrix = arm.data.bones[side + "Arm"].matrix_local.to_3x3()
        degrees = np.array([math.degrees(math.acos(max(-1.0, min(1.0, -(matrix @ (Quaternion(q) @ Vector((0, 1, 0)))).z))))
                            for q in rotations[side + "Arm"]])
        hanging[side] = dict(median=round(float(np.median(degrees)), 1),
                             within={str(d): round(float(np.mean(degrees <= d)), 3) for d in OBI_DOWN})
    return dict(pinned_depth_mm=depth, cmu_01_01_degrees_from_hanging=hanging)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=48)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", help="default bench/body.json, with --obi bench/body_obi.json")
    parser.add_argument("--obi", action="store_true", help="only how deep a hanging arm is in the kimono's obi (see obi)")
    args = parser.parse_args(argv)
    args.out = args.out or os.path.join(ROOT, "bench", "body_obi.json" if args.obi else "body.json")
    if args.frames < 2 or args.repeats < 1:
        print("body_check: --frames must be at least 2 and --repeats at least 1", file=sys.stderr)
        return 2
    import bpy

    started = time.time()
    result = dict(blender=bpy.app.version_string, python=platform.python_version(), cores=os.cpu_count())
    if args.obi:
        result.update(command="python scripts/body_check.py --obi", obi=obi())
    else:
        result.update(frames=args.frames, repeats=args.repeats, cost_ms=cost(args.frames, args.repeats), bound=bound(),
                      real_motion=real_motion())
    result["seconds"] = round(time.time() - started, 1)
    temporary = args.out + ".tmp"
    with open(temporary, "w") as handle:
        json.dump(result, handle, indent=1)
        handle.write("\n")
    os.replace(temporary, args.out)
    for way, figures in result.get("cost_ms", {}).items():
        print(f"{way:28s} {figures['ms']:7.2f} ms a frame")
    print(f"wrote {os.path.relpath(args.out, ROOT)} in {result['seconds']} s")
    return 0
