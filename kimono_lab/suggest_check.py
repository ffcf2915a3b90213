"""Examples added by Suggest Next Pose against evenly spaced ones: the sleeve's error at held-out
simulated poses of a real clip as a joint's examples grow, one curve per way of choosing them.

    python scripts/suggest_check.py [--joint ElbowLeft] [--count 4] [--held-out 6] [--quality draft]
                                    [--cache out/suggest_check] [--out bench/suggest.json]
                                    [--plot docs/suggest_vs_even.png]

On the sample kimono: the joint's committed examples are removed, the sample clip (CMU 01_01) is
retargeted onto the armature and read as ``evaluate`` reads it, and split in time: the first
half is the motion the examples are chosen for, the second the test. ``--held-out`` frames of
the second half, as unlike each other as it allows (``spread_frames``), are simulated with the
other bones at rest: the truth, never an example (both halves pick farthest-first, so drawn
from one motion the suggestions would be the held-out poses themselves). Then, for
n = 1 .. ``--count`` examples:

* **suggested**: the n-th example is the frame of the first half ``Suggest Next Pose`` names for
  the database of the n - 1 before it (``core.coverage.suggest``, its default separation),
  made with Simulate Examples; the curve is one growing database;
* **even**: n examples evenly spaced about the rig's own hinge (the flexion the sample's elbow
  examples are made about), ``k / n`` of the first half's largest bend for k = 1 .. n.

The error is the per-vertex distance in mm over the joint's region between the driven garment
(the garment's own mode) and the truth, averaged over the held-out poses; n = 0 is skinning.
Every simulation is cached by pose and quality in ``--cache``, so a stopped run resumes.
"""
import argparse
import math
import os
import sys
import tempfile
import time

import numpy as np

from . import results as results_io

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLIP = os.path.join(ROOT, "assets", "mocap", "cmu_01_01.bvh")
WAYS = ("suggested", "even")


def log(message):
    print(message, file=sys.stderr, flush=True)


class Shapes:
    """Simulated shapes cached on disk by quality and name: rest-space examples, posed truths."""

    def __init__(self, directory, quality):
        self.directory, self.quality = directory, quality
        os.makedirs(directory, exist_ok=True)
        self.seconds = {}

    def get(self, name, make):
        path = os.path.join(self.directory, f"{self.quality}_{name}.npy")
        if os.path.exists(path):
            return np.load(path)
        started = time.perf_counter()
        from kimono_addon.blender.examples import simulate

        shape = simulate.run(make())
        self.seconds[name] = round(time.perf_counter() - started, 1)
        log(f"  simulated {name} in {self.seconds[name]:.0f} s")
        np.save(path + ".partial.npy", shape.astype(np.float32))
        os.replace(path + ".partial.npy", path)
        return np.load(path)


def clip_rotations(garment, joint):
    """The joint's rotation at every frame of the sample clip retargeted onto the garment's rig."""
    import bpy

    from kimono_addon.blender.examples import suggest
    from kimono_addon.blender.pipeline import motion

    motion.retarget_bvh(CLIP, None, [garment])
    scene = bpy.context.scene
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    return frames, np.array(suggest.joint_rotations(garment, joint, frames))


def even_rotations(rig, joint, count, largest):
    """``count`` flexions about the rig's hinge, evenly spaced up to ``largest`` degrees."""
    from .assets import poses

    side = poses.JOINTS[joint][1]
    return [(f"E{largest * k / count:05.1f}", tuple(poses.elbow_q(rig, side, largest * k / count)))
            for k in range(1, count + 1)]


def sleeve_error(view, garment, region, pose, truth):
    """Mean distance (mm) over ``region`` between the garment driven at ``pose`` and ``truth``."""
    from kimono_addon.blender import garment as garment_model
    from kimono_addon.core import fidelity

    from .accuracy import joint_rotations

    database = garment_model.database_of(garment)
    view.pose(pose)
    ratios = database.evaluate(joint_rotations(database, pose)).ratios
    driven = view.evaluated({t.name: float(r) for t, r in zip(database.targets, ratios)})
    return float(fidelity.vertex_errors(driven, truth)[region].mean() * 1000.0)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--joint", default="ElbowLeft", choices=["ElbowLeft", "ElbowRight"])
    parser.add_argument("--count", type=int, default=4, help="examples per way, at most")
    parser.add_argument("--held-out", type=int, default=6, help="held-out poses from the clip")
    parser.add_argument("--quality", choices=["draft", "final"], default="draft")
    parser.add_argument("--cache", default=os.path.join(ROOT, "out", "suggest_check"))
    parser.add_argument("--out", default=os.path.join(ROOT, "bench", "suggest.json"))
    parser.add_argument("--plot", default=os.path.join(ROOT, "docs", "suggest_vs_even.png"))
    args = parser.parse_args()
    import bpy

    from kimono_addon.blender import scene_data
    from kimono_addon.blender.examples import capture, editing, simulate
    from kimono_addon.blender.pipeline import scene
    from kimono_addon.core import coverage
    from kimono_addon.core import quaternion as qn

    from .accuracy import Scene, build_scene
    from .assets import poses

    scene.ensure_registered()
    started = time.perf_counter()
    shapes = Shapes(args.cache, args.quality)
    with tempfile.TemporaryDirectory() as directory:
        bpy.ops.wm.open_mainfile(filepath=build_scene(directory))
        garment, body = bpy.data.objects["Kimono"], bpy.data.objects["Body"]
        joint = garment.kimono.joints[args.joint]
        rig = garment.kimono.armature
        frames, rotations = clip_rotations(garment, joint)
        for name in [t.name for t in garment.kimono.targets if t.joint == args.joint]:
            editing.remove_example(garment, name)
        half = len(frames) // 2
        bends = coverage.angles_to_examples(rotations[:half], qn.IDENTITY)[:, 0]
        largest = float(math.ceil(bends.max()))
        held = [frames[half + i] for i in poses.spread_frames({joint.bone: rotations[half:]}, args.held_out)]
        region = scene_data.group_weights(garment, [joint.region])[:, 0] > 0
        log(f"{args.joint}: frames {frames[0]}-{frames[half - 1]} bent up to {largest:.0f} deg; held out {held}")

        truths = {}
        for frame in held:
            pose = {joint.bone: tuple(rotations[frames.index(frame)])}
            truths[frame] = (pose, shapes.get(f"H{frame:04d}", lambda pose=pose, frame=frame: simulate.settling(
                garment, rig, pose, body, ["Pin"], args.quality, f"held-out frame {frame}", region=region)))

        def error_with(examples):
            """The mean sleeve error over the held-out poses with the joint's examples ``examples``
            ({name: rotation}, simulated if not cached) and no other."""
            for name in [t.name for t in garment.kimono.targets if t.joint == args.joint]:
                editing.remove_example(garment, name)
            for name, rotation in examples.items():
                rest = shapes.get(name, lambda: simulate.simulation(garment, args.joint, rotation, body, ["Pin"],
                                                                    args.quality, name))
                capture.add_example(garment, args.joint, rotation, rest, name, f"simulated:{args.quality}")
            return float(np.mean([sleeve_error(view, garment, region, pose, truth) for pose, truth in truths.values()]))

        view = Scene()  # posed by hand from here on: the clip's action is cleared
        curves = {way: [error_with({})] for way in WAYS}
        chosen = {"suggested": {}, "even": {}}
        for n in range(1, args.count + 1):
            # Suggested: one more example where the clip is farthest from the n - 1 made so far.
            index = coverage.suggest(rotations[:half], list(chosen["suggested"].values()), count=1)
            if index:
                chosen["suggested"][f"S{frames[index[0]]:04d}"] = tuple(rotations[index[0]])
            curves["suggested"].append(error_with(chosen["suggested"]))
            # Even: n examples spaced over the bend, in place of the n - 1 before.
            chosen["even"] = dict(even_rotations(rig, args.joint, n, largest))
            curves["even"].append(error_with(chosen["even"]))
            log(f"n={n}: suggested {curves['suggested'][-1]:.1f} mm ({', '.join(chosen['suggested'])}), "
                f"even {curves['even'][-1]:.1f} mm ({', '.join(chosen['even'])})")
    result = {"command": results_io.command("suggest_check.py", sys.argv[1:], drop=("--out", "--plot", "--cache")),
              "blender": bpy.app.version_string, "joint": args.joint, "quality": args.quality,
              "clip": os.path.basename(CLIP), "chosen_from_frames": [frames[0], frames[half - 1]],
              "held_out_frames": held, "largest_bend_deg": largest,
              "sleeve_error_mm": curves, "examples": {w: list(c) for w, c in chosen.items()},
              "simulation_seconds": shapes.seconds,
              "seconds": round(time.perf_counter() - started, 1)}
    results_io.write_json(args.out, result)
    if args.plot:
        plot(args.plot, result)
    log(f"wrote {args.out} in {result['seconds']:.0f} s")
    return 0


def plot(path, result):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.6, 3.4), dpi=100)
    for way, label in (("suggested", "Suggest Next Pose"), ("even", "evenly spaced")):
        values = result["sleeve_error_mm"][way]
        ax.plot(range(len(values)), values, marker="o", label=label)
    ax.set_xlabel(f"{result['joint']} examples (0: skinning alone)")
    ax.set_ylabel("sleeve error, mean mm")
    first, last = result["chosen_from_frames"]
    ax.set_title(f"{result['clip']}: examples chosen on frames {first}-{last}, error at "
                 f"{len(result['held_out_frames'])} later frames ({result['quality']})", fontsize=8)
    ax.set_xticks(range(len(result["sleeve_error_mm"]["even"])))
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
