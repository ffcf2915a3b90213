"""The add-on's body guards beside the what-if guard bound to the skin (``guard_anchors``) on the
sample kimono: how deep the garment goes into the body, how far a vertex jumps between frames,
and what a frame costs. Ways (``WAYS``): ``none``, ``anchors``, ``exact`` (the add-on's exact
guard on the whole garment: a Shrinkwrap against the exposed skin, then the ray test) and
``fast`` (its fast guard: the body searched part by part).

    python scripts/guard_check.py [--out bench/guard.json] [--motions t_to_a cmu_01_01 arm_range]
                                  [--ways none anchors exact fast]

Motions: the demo's T-pose -> A-pose, CMU clip 01_01 retargeted (frames 2-121), and
``arm_range``: the arms through poses across their whole range (overhead, reaching forward,
crossed in front, behind the back, hands on the hips, a wave, hanging down, and 12 random
directions with random elbow bends, seeded), 8 frames from one to the next, none of them a pose
the anchors were bound at. The garment is driven in mode ``paper`` (the sample's), live.
Per way: on every 4th frame (``--depth-every``), garment vertices deeper than 2 mm inside the
posed body, by rays (``fidelity_motion.signed_depths``) and, for those, the exact winding number,
and the deepest such vertex; on every frame, the largest vertex step from the previous frame. Then, per way, the median time of a
frame (``frame_set`` and the garment evaluated, the body shown) over the motion, the ways
interleaved in blocks of 8 frames: a benchmark, so run it on an otherwise idle machine.
"""
import argparse
import json
import math
import os
import sys
import tempfile
import time

import numpy as np

from . import accuracy, fidelity_motion
from . import results as results_io

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WAYS = ("none", "anchors", "exact", "fast")
MOTIONS = ("t_to_a", "cmu_01_01", "arm_range")
STEP_FRAMES = 8  # frames from one arm_range pose to the next
# World directions (front = -Y, up = +Z) of the left upper arm and forearm; the right arm mirrors
# them (x -> -x). Named poses the guard was not bound with, then random ones.
POSTURES = {
    "rest": ((1, 0, 0), (1, 0, 0)),
    "overhead": ((0.15, 0, 1), (0.05, 0, 1)),
    "forward": ((0.1, -1, 0), (0, -1, 0)),
    "crossed_in_front": ((-0.3, -0.9, -0.2), (-1, -0.2, 0)),
    "behind_the_back": ((0.1, 0.5, -0.85), (-0.9, 0.3, 0.1)),
    "hands_on_hips": ((0.55, 0.25, -0.8), (-0.6, -0.3, -0.75)),
    "wave": ((1, 0, 0.3), (0.3, 0, 1)),
    "down": ((0.05, 0, -1), (0.05, -0.15, -1)),
}
SEQUENCE = [("rest", "rest"), ("overhead", "overhead"), ("forward", "down"), ("crossed_in_front", "crossed_in_front"),
            ("down", "down"), ("behind_the_back", "behind_the_back"), ("hands_on_hips", "hands_on_hips"),
            ("wave", "hands_on_hips"), ("down", "wave"), ("overhead", "forward"), ("rest", "rest")]
RANDOM_POSES, SEED = 12, 20
ARM_BONES = {"left": ("LeftArm", "LeftForeArm"), "right": ("RightArm", "RightForeArm")}


def random_postures(count, seed):
    """Arm directions not pointing into the torso, with an elbow bend of 0-130 degrees forward."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        upper = rng.normal(size=3)
        upper /= np.linalg.norm(upper)
        if upper[0] < -0.2 and upper[1] > -0.5:  # across the body without going in front of it
            continue
        bend = math.radians(rng.uniform(0.0, 130.0))
        forward = np.array([0.0, -1.0, 0.0])
        forward = forward - np.dot(forward, upper) * upper  # the body's front, across the upper arm
        length = np.linalg.norm(forward)
        forward = forward / length if length > 1e-6 else np.array([0.0, 0.0, 1.0])
        fore = math.cos(bend) * upper + math.sin(bend) * forward
        out.append((tuple(upper), tuple(fore)))
    return out


def aim(armature, bone_name, direction):
    """Point the bone along a world direction by the shortest turn from where it points with its
    own rotation at rest (its parent as posed now)."""
    import bpy
    from mathutils import Vector

    bone = armature.pose.bones[bone_name]
    bone.rotation_mode = "QUATERNION"
    bone.rotation_quaternion = (1, 0, 0, 0)
    bpy.context.view_layer.update()
    rest = (armature.matrix_world @ bone.matrix).to_quaternion()
    current = rest @ Vector((0, 1, 0))
    turn = current.rotation_difference(Vector(direction).normalized())
    bone.rotation_quaternion = (rest.inverted() @ turn @ rest).normalized()


def animate_arm_range(armature):
    """Keyframe ``SEQUENCE`` then the random postures, ``STEP_FRAMES`` apart; the last frame."""
    import bpy

    poses = [(POSTURES[a], POSTURES[b]) for a, b in SEQUENCE]
    randoms = random_postures(2 * RANDOM_POSES, SEED)
    poses += list(zip(randoms[0::2], randoms[1::2]))
    frame = 1
    for left, right in poses:
        for side, (upper, fore) in (("left", left), ("right", right)):
            if side == "right":
                upper, fore = (-upper[0], upper[1], upper[2]), (-fore[0], fore[1], fore[2])
            arm, forearm = ARM_BONES[side]
            aim(armature, arm, upper)
            aim(armature, forearm, fore)
            for name in (arm, forearm):
                armature.pose.bones[name].keyframe_insert("rotation_quaternion", frame=frame)
        frame += STEP_FRAMES
    last = frame - STEP_FRAMES
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, last
    return last


def open_motion(label, blend, cmu_frames="2:121"):
    """The sample kimono's scene ``blend`` opened and animated with motion ``label`` (one of
    ``MOTIONS``), the other meshes than the garment and the body hidden: the garment, the body,
    and the first and last frames."""
    import bpy

    from kimono_addon.blender.pipeline import motion, scene

    from . import demo_scene

    bpy.ops.wm.open_mainfile(filepath=blend)
    garment, body = bpy.data.objects["Kimono"], bpy.data.objects["Body"]
    if label == "t_to_a":
        demo_scene.animate(48)
        start, end = 1, 48
    elif label == "cmu_01_01":
        motion.retarget_bvh(fidelity_motion.CLIP, None, [garment], cmu_frames)
        start, end = scene.frame_range(cmu_frames, bpy.context.scene)[:2]
    else:
        start, end = 1, animate_arm_range(garment.kimono.armature)
    for obj in bpy.context.scene.objects:
        if obj.type == "MESH" and obj not in (garment, body):
            obj.hide_viewport = True
    return garment, body, start, end


def each_motion(motions, cmu_frames="2:121"):
    """The sample kimono's scene, built once into a temporary folder, opened again for each of
    ``motions``: yields the label, the garment, the body, and the first and last frames."""
    from kimono_addon.blender.pipeline import scene

    scene.ensure_registered()
    with tempfile.TemporaryDirectory() as directory:
        blend = accuracy.build_scene(directory)
        for label in motions:
            yield (label, *open_motion(label, blend, cmu_frames))


def show(garment, way):
    """Only ``way``'s modifiers on."""
    from kimono_addon.blender.guard import body_guard

    from . import guard_anchors_blender

    body_guard.set_ways(garment, way.upper() if way in ("exact", "fast") else "OFF")
    anchors = garment.modifiers.get(guard_anchors_blender.MODIFIER)
    if anchors is not None:
        anchors.show_viewport = way == "anchors"


def frame_times(garment, start, end, block=8, repeats=2, ways=WAYS, show=show):
    """Median seconds of a frame per way (``show(garment, way)`` switches to it), interleaved in
    blocks so that a change of the machine's load hits every way alike."""
    import bpy

    times = {w: [] for w in ways}
    buffer = np.empty(len(garment.data.vertices) * 3)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    for _ in range(repeats):
        for first in range(start, end + 1, block):
            for way in ways:
                show(garment, way)
                bpy.context.scene.frame_set(max(start, first - 1))
                for frame in range(first, min(end, first + block - 1) + 1):
                    began = time.perf_counter()
                    bpy.context.scene.frame_set(frame)
                    garment.evaluated_get(depsgraph).data.vertices.foreach_get("co", buffer)
                    times[way].append(time.perf_counter() - began)
    return {w: float(np.median(t)) for w, t in times.items()}


def run(label, garment, body, start, end, stride=1, ways=WAYS):
    """Per frame and way of ``ways`` the largest vertex step; on every ``stride``-th frame the
    vertices deeper than 2 mm, by rays and then by winding."""
    import bpy

    from kimono_addon.blender.examples import cloth

    rows = {w: {"frames": [], "deeper_than_2mm": [], "deeper_than_2mm_by_winding": [], "deepest_mm": [], "step_mm": []}
            for w in ways}
    previous = {}
    for frame in range(start, end + 1):
        measured = (frame - start) % stride == 0
        for way in ways:
            show(garment, way)
            bpy.context.scene.frame_set(frame)
            depsgraph = bpy.context.evaluated_depsgraph_get()
            co = cloth.evaluated_positions(garment, depsgraph)
            if way in previous:
                rows[way]["step_mm"].append(float(np.linalg.norm(co - previous[way], axis=1).max() * 1000))
            previous[way] = co
            if not measured:
                continue
            triangles = fidelity_motion.body_triangles(body, depsgraph)
            depth, deep, inside = fidelity_motion.deeper_than_goal(fidelity_motion.surface_tree(*triangles),
                                                                   triangles, co)
            row = rows[way]
            row["frames"].append(frame)
            row["deeper_than_2mm"].append(int(deep.sum()))
            row["deeper_than_2mm_by_winding"].append(int(inside.sum()))
            row["deepest_mm"].append(float(-depth[inside].min() * 1000) if inside.any() else 0.0)
        if measured:
            print(f"{label} frame {frame}/{end}: " + ", ".join(
                f"{w} {rows[w]['deeper_than_2mm_by_winding'][-1]}" for w in ways), file=sys.stderr, flush=True)
    summary = {}
    for way, r in rows.items():
        summary[way] = {"vertex_frames_deeper_than_2mm": int(sum(r["deeper_than_2mm_by_winding"])),
                        "frames_with_any": int(np.count_nonzero(r["deeper_than_2mm_by_winding"])),
                        "frames_measured": len(r["frames"]),
                        "deepest_mm": max(r["deepest_mm"]), "max_vertex_step_mm": max(r["step_mm"], default=0.0)}
    return {"frames": [start, end], "depth_every": stride, "summary": summary, "per_frame": rows}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.join(REPO, "bench", "guard.json"))
    parser.add_argument("--motions", nargs="+", default=list(MOTIONS), choices=MOTIONS)
    parser.add_argument("--cmu-frames", default="2:121")
    parser.add_argument("--no-depth", action="store_true", help="the frame times only")
    parser.add_argument("--depth-every", type=int, default=4, help="measure the depth on every N-th frame (steps: all)")
    parser.add_argument("--ways", nargs="+", default=list(WAYS), choices=WAYS)
    args = parser.parse_args(argv)

    import bpy

    from kimono_addon.blender.guard import body_guard

    from . import guard_anchors_blender

    started = time.perf_counter()
    results = {}
    for label, garment, body, start, end in each_motion(args.motions, args.cmu_frames):
        began = time.perf_counter()
        if "anchors" in args.ways:
            guard_anchors_blender.add(garment, body)
        bind_s = time.perf_counter() - began
        body_guard.add_body_guard(garment, body)  # the add-on's defaults: both guards, on the whole garment
        garment.kimono.enabled = True  # driven live, as it plays
        results[label] = {} if args.no_depth else run(label, garment, body, start, end, args.depth_every, args.ways)
        results[label]["bind_seconds"] = round(bind_s, 1)
        results[label]["frame_ms"] = {w: t * 1000.0 for w, t in frame_times(garment, start, end, ways=args.ways).items()}
        if "anchors" in args.ways:
            results[label]["anchored_vertices"] = int(np.count_nonzero(np.array(
                [d.value for d in garment.data.attributes[guard_anchors_blender.ATTRIBUTE.format(0)].data]) >= 0))
    words = sys.argv[1:] if argv is None else argv
    out = {"command": results_io.command("guard_check.py", words, drop=("--out",)), "blender": bpy.app.version_string,
           "motions": results, "seconds": round(time.perf_counter() - started, 1)}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print("| motion | way | vertex-frames deeper than 2 mm by winding (frames of those measured) | deepest mm "
          "| largest vertex step mm |")
    print("| --- | --- | ---: | ---: | ---: |")
    for label, res in results.items():
        for way, s in res.get("summary", {}).items():
            print(f"| {label} | {way} | {s['vertex_frames_deeper_than_2mm']} "
                  f"({s['frames_with_any']} of {s['frames_measured']}) | "
                  f"{s['deepest_mm']:.1f} | {s['max_vertex_step_mm']:.1f} |")
        print(f"{label}: ms a frame " + ", ".join(f"{w} {t:.2f}" for w, t in res["frame_ms"].items())
              + (f"; {res['anchored_vertices']} vertices anchored in {res['bind_seconds']} s"
                 if "anchored_vertices" in res else ""))
    print(f"wrote {args.out} in {out['seconds']} s")
    return 0
