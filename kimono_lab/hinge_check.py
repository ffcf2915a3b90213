"""Whether retargeted elbows bend about the target rig's own hinge: CMU 01_01 onto the sample rig,
baked as the retarget did before the hinge was kept (each bone's twist from the rest correction
alone) and as it does now.

    python scripts/hinge_check.py [--bvh assets/mocap/cmu_01_01.bvh] [--bvh-scale 0.056]
        [--blend assets/kimono/base.blend] [--armature Armature] [--frames A:B] [--out bench/hinge.json]

For each arm and way, over every frame of the clip (read back from the baked, evaluated pose):
the forearm's local rotation *off its hinge* (the angle to the nearest turn about the hinge axis
alone, ``core.retarget.off_hinge_angle``; the axis by ``core.retarget.hinge_axis``), over all
frames and over those where the elbow is bent at least ``HINGE_BLEND[1]`` degrees (the hinge kept
in full); the upper arm's *twist* (its local rotation's turn about its own axis, swing-twist);
the elbow's bend. Then the largest angle, over every mapped bone and frame, between a rig bone's
direction and its source bone's: the hinge is kept by turning bones about their own directions.
"""
import argparse
import os
import sys
import time

import numpy as np

from . import results as results_io

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLIP = os.path.join(REPO, "assets", "mocap", "cmu_01_01.bvh")
BLEND = os.path.join(REPO, "assets", "kimono", "base.blend")
WAYS = {"before": False, "after": True}  # way -> keep_hinge


def _stats(values):
    values = np.asarray(values, dtype=float)
    if not len(values):
        return {"frames": 0}
    return {"frames": int(len(values)), "median": round(float(np.median(values)), 4),
            "p95": round(float(np.percentile(values, 95)), 4), "max": round(float(np.max(values)), 4)}


def _record(scene, source, rig, source_bones, rig_bones, frames):
    """Source bone -> (frames, 3, 3) and rig bone -> (frames, 3, 3) world frames, as evaluated."""
    from kimono_addon.blender.retarget import transfer

    source_frames = {b: np.empty((len(frames), 3, 3)) for b in source_bones}
    rig_frames = {b: np.empty((len(frames), 3, 3)) for b in rig_bones}
    for i, frame in enumerate(frames):
        scene.frame_set(frame)
        for bone, m in transfer.world_pose(source, source_bones).items():
            source_frames[bone][i] = m
        for bone, m in transfer.world_pose(rig, rig_bones).items():
            rig_frames[bone][i] = m
    return source_frames, rig_frames


def _local(rest, bone, parent, frames):
    """The bone's local rotation (its pose relative to its rest, relative to its posed parent)."""
    local = np.swapaxes(rest[bone], -1, -2)
    if parent is not None:
        local = local @ rest[parent] @ np.swapaxes(frames[parent], -1, -2)
    return local @ frames[bone]


def measure(rest, parents, hinges, forward, source_frames, rig_frames, mapping):
    """The figures of one way: per arm (forearm -> upper arm in ``hinges``), and the directions."""
    from kimono_addon.core import retarget as rt

    arms = {}
    for fore, upper in hinges.items():
        axis = rt.hinge_axis(rest[upper], rest[fore], forward)
        pair = rest[upper].T @ rest[fore]  # the forearm's local rotation, whatever lies between
        local_fore = pair.T @ np.swapaxes(rig_frames[upper], -1, -2) @ rig_frames[fore]
        along_u, along_f = rig_frames[upper][:, :, 1], rig_frames[fore][:, :, 1]
        bend = np.degrees(np.arctan2(np.linalg.norm(np.cross(along_u, along_f), axis=-1),
                                     np.sum(along_u * along_f, axis=-1)))
        off = np.degrees(rt.off_hinge_angle(local_fore, axis))
        full = bend >= rt.HINGE_BLEND[1]
        twist = np.degrees(rt.twist_angle(_local(rest, upper, parents[upper], rig_frames)))
        arms[fore] = {"upper_arm": upper, "hinge_axis_local": [round(float(v), 6) for v in axis],
                      "hinge_axis_rest_world": [round(float(v), 6) for v in rest[fore] @ axis],
                      "off_hinge_deg": _stats(off), "off_hinge_deg_bent": _stats(off[full]),
                      "upper_twist_abs_deg": _stats(np.abs(twist)),
                      "upper_twist_deg_median": round(float(np.median(twist)), 4),
                      "bend_deg": _stats(bend),
                      "bend_share": {"below_blend": round(float(np.mean(bend < rt.HINGE_BLEND[0])), 4),
                                     "in_blend": round(float(np.mean((bend >= rt.HINGE_BLEND[0]) & ~full)), 4),
                                     "full": round(float(np.mean(full)), 4)}}
    worst = 0.0
    for source_bone, rig_bone in mapping.items():
        a, b = source_frames[source_bone][:, :, 1], rig_frames[rig_bone][:, :, 1]
        a = a / np.linalg.norm(a, axis=-1, keepdims=True)
        b = b / np.linalg.norm(b, axis=-1, keepdims=True)
        chord = float(np.linalg.norm(a - b, axis=-1).max())  # the angle from the chord: exact near 0
        worst = max(worst, float(np.degrees(2.0 * np.arcsin(min(1.0, chord / 2.0)))))
    return {"arms": arms, "direction_max_deg": worst}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bvh", default=CLIP)
    parser.add_argument("--bvh-scale", type=float, default=0.056)
    parser.add_argument("--blend", default=BLEND, help="the scene holding the rig the clip drives")
    parser.add_argument("--armature", default="Armature")
    parser.add_argument("--frames", help="A:B, the frames measured (default: the clip's, at the scene's rate)")
    parser.add_argument("--out", default=os.path.join(REPO, "bench", "hinge.json"))
    args = parser.parse_args(argv)

    import bpy

    from kimono_addon.blender.pipeline import motion
    from kimono_addon.blender.pipeline.errors import PipelineError
    from kimono_addon.blender.retarget import transfer
    from kimono_addon.core import retarget as rt

    started = time.perf_counter()
    if not os.path.isfile(args.blend):
        print(f"--blend {args.blend}: no such file", file=sys.stderr)
        return 2
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
    rig = bpy.data.objects.get(args.armature)
    if rig is None or rig.type != "ARMATURE":
        print(f"--armature {args.armature}: no armature of that name in {args.blend}", file=sys.stderr)
        return 2
    scene = bpy.context.scene
    try:
        source = motion.import_bvh(args.bvh, args.bvh_scale)
        mapping = transfer.map_for(source, rig)
    except (PipelineError, ValueError) as error:
        print(str(error), file=sys.stderr)
        return 2
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    if args.frames:
        try:
            start, end = (int(v) for v in args.frames.split(":"))
        except ValueError:
            start = end = None
        if start is None or not frames[0] <= start <= end <= frames[-1]:
            print(f"--frames {args.frames}: give A:B within the clip's frames {frames[0]}:{frames[-1]}", file=sys.stderr)
            return 2
        frames = list(range(start, end + 1))
    rest = transfer.world_rest(rig)
    parents = {b.name: (b.parent.name if b.parent else None) for b in rig.data.bones}
    hinges = transfer.elbow_hinges(rig, mapping.values())
    forward = transfer.facing(rig)
    rig_bones = sorted(set(mapping.values()) | {parents[u] for u in hinges.values() if parents[u]})
    ways = {}
    for way, keep in WAYS.items():
        transfer.bake_retarget(scene, source, rig, frames[0], frames[-1], bone_map=mapping, keep_hinge=keep)
        recorded = _record(scene, source, rig, list(mapping), rig_bones, frames)
        ways[way] = measure(rest, parents, hinges, forward, *recorded, mapping)
    words = sys.argv[1:] if argv is None else argv
    out = {"command": results_io.command("hinge_check.py", words, drop=("--out",)),
           "blender": bpy.app.version_string, "clip": os.path.basename(args.bvh), "bvh_scale": args.bvh_scale,
           "frames": [frames[0], frames[-1]], "fps": scene.render.fps / scene.render.fps_base,
           "hinge_blend_deg": list(rt.HINGE_BLEND), "hinge_bent_rest_deg": rt.HINGE_BENT_REST,
           "forward": [round(float(v), 6) for v in forward],
           "ways": ways, "seconds": round(time.perf_counter() - started, 1)}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    results_io.write_json(args.out, out)
    print("| arm | way | off hinge: median / p95 (deg) | bent >= 25 deg: median / p95 | upper-arm twist: median / p95 "
          "of abs (deg) | directions: max (deg) |")
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for fore in hinges:
        for way in WAYS:
            arm = ways[way]["arms"][fore]
            off, bent, twist = arm["off_hinge_deg"], arm["off_hinge_deg_bent"], arm["upper_twist_abs_deg"]
            print(f"| {fore} | {way} | {off['median']:.2f} / {off['p95']:.2f} | {bent.get('median', 0):.2f} / "
                  f"{bent.get('p95', 0):.2f} | {twist['median']:.1f} / {twist['p95']:.1f} | "
                  f"{ways[way]['direction_max_deg']:.1e} |")
    print(f"wrote {args.out} in {out['seconds']} s")
    return 0

