"""Where the handler's time goes, line by line, on the benchmark's sample kimono.

    python scripts/profile_handler.py [--frames 48] [--repeats 4] [--out bench/handler_profile.txt]

Plays the scene ``scripts/bench.py`` measures (the sample kimono driven by CMU 01_01, or its
synthetic stand-in) with line_profiler on the per-frame functions, and writes their line
timings. line_profiler slows every line down, so read shares, not totals; the totals are in
``bench/results.json``.

It also times one and the same RNA read (a pose bone's ``rotation_mode``) in three places:
inside the pre handler the first time in the frame, inside it again straight after, and in a
plain loop outside any frame. Blender's evaluation of the frame before the handler runs leaves
the CPU caches cold, and the difference between those numbers is that cost.
"""
import argparse
import io
import os
import statistics
import sys
import time
import timeit

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=48)
    parser.add_argument("--repeats", type=int, default=4)
    parser.add_argument("--out", default=os.path.join(ROOT, "bench", "handler_profile.txt"))
    args = parser.parse_args()
    try:
        from line_profiler import LineProfiler
    except ImportError:
        raise SystemExit("line_profiler is missing: pip install -r requirements-profile.txt")
    import bpy

    import kimono_addon
    from kimono_addon.blender.drive import runtime

    from . import bench

    kimono_addon.register()
    if bench.kimono_complete():
        _, garment = bench.build_kimono(args.frames)
        for obj in bpy.context.scene.objects:
            if obj.type == "MESH" and obj is not garment:
                obj.hide_viewport = True  # as in the benchmark: the garment alone
    else:
        _, garment = bench.build_synthetic(27700, 4, 18, args.frames)
    scene = bpy.context.scene
    armature = garment.kimono.armature
    bone = next(iter(runtime.compiled(garment).joint_bones.values()))

    first, again = [], []

    def probe(scene, depsgraph=None):
        bones = armature.pose.bones
        start = time.perf_counter()
        bones.get(bone).rotation_mode
        middle = time.perf_counter()
        bones.get(bone).rotation_mode
        first.append((middle - start) * 1e6)
        again.append((time.perf_counter() - middle) * 1e6)

    profiler = LineProfiler()
    for function in runtime.per_frame_functions():
        profiler.add_function(getattr(function, "__wrapped__", function))

    def play():
        scene.frame_set(args.frames)
        for _ in range(args.repeats):
            for frame in range(1, args.frames + 1):
                scene.frame_set(frame)

    bpy.app.handlers.frame_change_pre.insert(0, probe)
    play()  # without the profiler, which slows every line down
    bpy.app.handlers.frame_change_pre.remove(probe)
    profiler.enable_by_count()
    play()
    profiler.disable_by_count()
    bones = armature.pose.bones
    outside = timeit.timeit(lambda: bones.get(bone).rotation_mode, number=20000) / 20000 * 1e6

    text = io.StringIO()
    text.write(f"# python scripts/profile_handler.py --frames {args.frames} --repeats {args.repeats}\n")
    text.write(f"# Blender {bpy.app.version_string}, {os.cpu_count()} CPUs; "
               f"{len(garment.data.vertices)} vertices, {len(garment.kimono.targets)} targets\n")
    text.write(f"# one RNA read (pose bone lookup + rotation_mode), median us: first in the pre handler "
               f"{statistics.median(first):.2f}, again straight after {statistics.median(again):.2f}, "
               f"in a loop outside frames {outside:.2f}\n\n")
    profiler.print_stats(stream=text, output_unit=1e-6, stripzeros=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as handle:
        # Paths relative to the repository: the report names files, not this checkout.
        handle.write(text.getvalue().replace(ROOT + os.sep, ""))
    print(text.getvalue().split("\n\n")[0])
    print(f"wrote {args.out}")
    kimono_addon.unregister()
    sys.stdout.flush()
    os._exit(0)  # the bpy wheel can hang or crash in Python's own shutdown


if __name__ == "__main__":
    main()
