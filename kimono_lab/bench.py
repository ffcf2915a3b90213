"""How close the add-on comes to the fastest way Blender can show the same shapes.

    python scripts/bench.py [--frames 48] [--repeats 5] [--cloth-frames 6] [--no-scaling]
                            [--big] [--out bench/results.json]

Every scene runs in a fresh process (the bpy wheel), so peak memory is per scene. Per scene:

  handler_us   the add-on's own Python time per frame (its frame_change_pre + frame_change_post
               handlers), median and p95 in microseconds, handler backend;
  writes       what writing key values costs Blender: the same values written by a pre handler
               that computes nothing, into the key values (which tags the Key: Blender then
               copies all of it, the reason the handler hands its ratios to drivers instead)
               and into the evaluated Key only (no tag; the original Key is left behind);
  full frames  ``scene.frame_set(f)`` plus the evaluated garment's vertices read back with
               ``foreach_get``, for: the handler backend, the drivers backend, the same values
               baked as F-curves on the keys (Blender's own cost: the limit), skinning only (the
               garment without keys) and Blender's cloth simulation of the same garment; only the
               measured garment is visible, the runs are interleaved in blocks of 8 frames with
               the order rotating, the motion is the same;
               each is reported as a ratio to the baked run (median over repeats of
               median-frame-time / baked median-frame-time in the same repeat);
  body guard   on the sample kimono, the handler backend with the body guard
               (``kimono.add_body_guard``) against the baked run, both with the body shown,
               which the guard needs evaluated: the operator's default in the viewport (the fast
               guard on the whole garment, the body searched part by part: ``guard_all``), the
               exact guard (a Shrinkwrap against the body's exposed skin on the whole garment,
               then the ray test: ``guard_exact_all``), the same limited to the joints' regions
               (``guard``), the Shrinkwrap alone (``guard_no_rays``), and a Shrinkwrap alone
               against the whole body surface (``guard_body``).

Scenes: the sample kimono (assets/kimono, driven by CMU 01_01 retargeted) when its assets are
complete, and a synthetic garment that scales in targets (18 -> 180), joints (4 -> 16) and
vertices (15k -> 120k). Exits with status 1 when the default backend's full frame on the
kimono (or its synthetic stand-in) is over 1.25x the baked run.
"""
import argparse
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time

from . import results as results_io

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KIMONO = os.path.join(ROOT, "assets", "kimono")
CMU_01_01 = os.path.join(ROOT, "assets", "mocap", "cmu_01_01.bvh")
LIMIT = 1.25


# ---------------------------------------------------------------------------------------------
# Scenes (inside a worker process)

# The body guard's settings measured: label -> body_guard.switch_body_guard's (regions only,
# against the exposed skin only, with the ray test) for the exact guard, FAST for the fast one.
FAST = "FAST"
GUARDS = {"guard_all": FAST, "guard_exact_all": (False, True, True), "guard": (True, True, True),
          "guard_no_rays": (False, True, False), "guard_body": (False, False, False)}


def build_synthetic(vertices=15000, joints=4, targets=18, frames=48):
    """A grid garment cut into one strip per joint, each strip skinned to its joint bone and
    limited to its region; ``targets`` examples spread over the joints; every joint swings."""
    import bpy
    import numpy as np
    from mathutils import Quaternion

    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    scene = bpy.context.scene
    data = bpy.data.armatures.new("Armature")
    rig = bpy.data.objects.new("Armature", data)
    scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    root = data.edit_bones.new("Root")
    root.head, root.tail = (0.0, 0.0, 0.0), (0.0, 0.0, 0.2)
    width = 1.0 / joints
    for j in range(joints):
        bone = data.edit_bones.new(f"J{j}")
        x = (j + 0.1) * width
        bone.head, bone.tail, bone.parent = (x, 0.0, 1.0), (x, 0.0, 0.0), root
    bpy.ops.object.mode_set(mode="OBJECT")
    for pose_bone in rig.pose.bones:
        pose_bone.rotation_mode = "QUATERNION"

    nx = max(joints * 4, int(round(math.sqrt(vertices * 1.5))))
    nz = max(2, int(round(vertices / nx)))
    xs, zs = np.meshgrid(np.linspace(0.0, 1.0, nx), np.linspace(0.0, 1.0, nz))
    co = np.stack([xs.ravel(), np.zeros(xs.size), zs.ravel()], axis=1)
    index = np.arange(nx * nz).reshape(nz, nx)
    quads = np.stack([index[:-1, :-1], index[:-1, 1:], index[1:, 1:], index[1:, :-1]], axis=-1).reshape(-1, 4)
    mesh = bpy.data.meshes.new("Garment")
    mesh.vertices.add(len(co))
    mesh.vertices.foreach_set("co", co.ravel())
    mesh.loops.add(quads.size)
    mesh.loops.foreach_set("vertex_index", quads.ravel())
    mesh.polygons.add(len(quads))
    mesh.polygons.foreach_set("loop_start", np.arange(0, quads.size, 4))
    mesh.update()
    mesh.validate()
    garment = bpy.data.objects.new("Garment", mesh)
    scene.collection.objects.link(garment)

    strip = np.minimum((co[:, 0] / width).astype(int), joints - 1)
    # Weight ramps up along the strip's height (1 at the bottom, 0 at the top), in 16 steps.
    ramp = np.round((1.0 - co[:, 2]) * 16) / 16
    root_group = garment.vertex_groups.new(name="Root")
    for value in np.unique(1.0 - ramp):
        if value > 0:
            root_group.add(np.flatnonzero(np.isclose(1.0 - ramp, value)).tolist(), float(value), "REPLACE")
    for j in range(joints):
        for name in (f"J{j}", f"R{j}"):
            group = garment.vertex_groups.new(name=name)
            for value in np.unique(ramp[strip == j]):
                if value > 0:
                    group.add(np.flatnonzero((strip == j) & np.isclose(ramp, value)).tolist(), float(value), "REPLACE")
    modifier = garment.modifiers.new("Armature", "ARMATURE")
    modifier.object = rig

    settings = garment.kimono
    settings.armature = rig
    for j in range(joints):
        joint = settings.joints.add()
        joint.name, joint.bone, joint.threshold, joint.region = f"J{j}", f"J{j}", 0.05, f"R{j}"
    garment.shape_key_add(name="Basis", from_mix=False)
    per_joint = [targets // joints + (1 if j < targets % joints else 0) for j in range(joints)]
    for j, count in enumerate(per_joint):
        for i in range(count):
            degrees = 70.0 * i / max(1, count - 1)
            name = f"J{j}_{i:03d}"
            block = garment.shape_key_add(name=name, from_mix=False)
            block.vertex_group = f"R{j}"
            offset = co.copy()
            offset[:, 1] += 0.05 * math.sin(math.radians(degrees) + 1.0) * np.sin(co[:, 2] * 9.0 + i)
            offset[:, 0] += 0.02 * np.cos(co[:, 2] * 7.0 + j)
            block.data.foreach_set("co", offset.astype(np.float32).ravel())
            target = settings.targets.add()
            target.name, target.joint = name, f"J{j}"
            target.rotation = Quaternion((1.0, 0.0, 0.0), math.radians(degrees))
    rig.animation_data_create()
    scene.frame_start, scene.frame_end = 1, frames
    for j in range(joints):
        pose_bone = rig.pose.bones[f"J{j}"]
        for frame in range(1, frames + 1, 4):
            phase = 2.0 * math.pi * (frame - 1) / frames + j
            pose_bone.rotation_quaternion = Quaternion((1.0, 0.0, 0.0), math.radians(35.0 + 40.0 * math.sin(phase)))
            pose_bone.keyframe_insert("rotation_quaternion", frame=frame)
    settings.enabled = True
    return rig, garment


def kimono_complete():
    manifest = os.path.join(KIMONO, "manifest.json")
    if not (os.path.isfile(os.path.join(KIMONO, "base.blend")) and os.path.isfile(manifest) and os.path.isfile(CMU_01_01)):
        return False
    with open(manifest) as handle:
        shapes = [t["shape"] for t in json.load(handle)["targets"] if isinstance(t["shape"], str)]
    return all(os.path.isfile(os.path.join(KIMONO, s)) for s in shapes)


def build_kimono(frames):
    import bpy

    from kimono_addon.blender.pipeline import motion

    folder = tempfile.mkdtemp(prefix="kimono_bench_")
    out = os.path.join(folder, "kimono.blend")
    done = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "kimono_cli.py"), "build", "--garment", "Kimono",
                           "--manifest", os.path.join(KIMONO, "manifest.json"), "--armature",
                           os.path.join(KIMONO, "base.blend"), "--out", out], capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(f"building the sample kimono failed: {done.stderr.strip()}")
    bpy.ops.wm.open_mainfile(filepath=out)
    garment = bpy.data.objects["Kimono"]
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, frames
    motion.retarget_bvh(CMU_01_01, None, [garment])
    garment.kimono.enabled = True
    return garment.kimono.armature, garment


# ---------------------------------------------------------------------------------------------
# Measuring (inside a worker process)

def _timed_handlers(samples):
    import bpy

    from kimono_addon.blender.drive import python_backend

    def wrap(function):
        def timed(scene, depsgraph=None):
            start = time.perf_counter()
            function(scene, depsgraph)
            samples.append(time.perf_counter() - start)
        timed.__name__ = function.__name__
        return timed

    for handler_list, function in ((bpy.app.handlers.frame_change_pre, python_backend.on_frame_change_pre),
                                   (bpy.app.handlers.frame_change_post, python_backend.on_frame_change_post)):
        handler_list[handler_list.index(function)] = wrap(function)


def count_writes():
    """Count the handler's key-value writes (each makes Blender evaluate the garment again), as
    ``runtime.observe`` reports them; the list holds the count."""
    from kimono_addon.blender.drive import runtime

    count = [0]

    def counted(garment, how):
        count[0] += 1

    runtime.observe(counted)
    return count


def measure(config):
    import bpy
    import numpy as np

    import kimono_addon
    kimono_addon.register()
    writes = count_writes()
    frames = config["frames"]
    if config["scene"] == "kimono":
        rig, garment = build_kimono(frames)
        for obj in bpy.context.scene.objects:
            if obj.type == "MESH" and obj is not garment:
                obj.hide_viewport = obj.hide_render = True  # the body: measure the garment alone
    else:
        rig, garment = build_synthetic(config["vertices"], config["joints"], config["targets"], frames)
    from kimono_addon.blender.drive import native_backend

    scene = bpy.context.scene
    key = garment.data.shape_keys
    names = [t.name for t in garment.kimono.targets]

    # The handler's values on every frame: baked as F-curves on a copy of the garment.
    values, all_values = {}, {}
    for frame in range(1, frames + 1):
        scene.frame_set(frame)
        values[frame] = [key.key_blocks[n].value for n in names]
        all_values[frame] = np.empty(len(key.key_blocks), dtype=np.float32)
        key.key_blocks.foreach_get("value", all_values[frame])
    copies = {}
    for label in ("drivers", "baked", "skinning", "cloth", "writes"):
        copy = garment.copy()
        copy.data = garment.data.copy()
        copy.name = f"{garment.name}_{label}"
        copy.kimono.enabled = label == "drivers"
        if copy.data.shape_keys.animation_data is not None:
            copy.data.shape_keys.animation_data_clear()  # the handler's drivers, copied with the Key
        scene.collection.objects.link(copy)
        copies[label] = copy
    copies["drivers"].kimono.backend = "drivers"
    baked_key = copies["baked"].data.shape_keys
    for frame in range(1, frames + 1):
        for name, value in zip(names, values[frame]):
            block = baked_key.key_blocks[name]
            block.value = value
            block.keyframe_insert("value", frame=frame)
    for label in ("skinning", "cloth"):
        copies[label].shape_key_clear()
    if config["cloth_frames"]:
        cloth = copies["cloth"].modifiers.new("Cloth", "CLOTH")
        cloth.point_cache.frame_start, cloth.point_cache.frame_end = 1, frames
    else:
        scene.collection.objects.unlink(copies.pop("cloth"))

    # What writing key values costs: the same values written from a pre handler without any
    # evaluation, into the key values (the Key is tagged: Blender then copies the whole Key,
    # every key block's coordinates, to its evaluated copy) or straight into the evaluated Key
    # (no tag, no copy; the original is left behind).
    writes_key = copies["writes"].data.shape_keys
    writing = {"mode": None}

    def write_values(scene, depsgraph=None):
        wanted = all_values.get(scene.frame_current)
        if writing["mode"] is None or wanted is None:
            return
        if writing["mode"] == "write_tagged":
            writes_key.key_blocks.foreach_set("value", wanted)
            writes_key.update_tag()
        else:
            writes_key.evaluated_get(scene.view_layers[0].depsgraph).key_blocks.foreach_set("value", wanted)

    bpy.app.handlers.frame_change_pre.append(write_values)
    handler_samples = []
    _timed_handlers(handler_samples)
    objects = {"handler": garment, **copies}
    objects["write_tagged"] = objects["write_evaluated"] = objects.pop("writes")
    # The body guard (body_guard.add_body_guard) on the handler's garment: it needs the body
    # evaluated, so it is compared with the baked run with the body shown as well.
    body = bpy.data.objects.get("Body") if config["scene"] == "kimono" else None
    guard = None
    if body is not None:
        from kimono_addon.blender.guard import body_guard, parts

        guard = body_guard.add_body_guard(garment, body, regions_only=True)  # the regions' group, for ``guard``
        body_guard.to_last(garment, parts.add_parts_guard(garment, body))  # the fast guard as by default: everywhere
        for label in GUARDS:
            objects[label] = garment
        objects["baked_body"] = copies["baked"]
    buffers = {label: np.empty(len(obj.data.vertices) * 3) for label, obj in objects.items()}

    def activate(label):
        for other_label, obj in objects.items():
            obj.hide_viewport = objects[label] is not obj
        # The handler runs on every driven garment, hidden or not: drive only while it is measured.
        garment.kimono.enabled = label == "handler" or label in GUARDS
        if guard is not None:
            setting = GUARDS.get(label)
            if setting == FAST:
                body_guard.set_ways(garment, FAST)  # the exact guard off in the viewport
            else:
                body_guard.switch_body_guard(garment, body, setting is not None, *(setting or (False, True, True)))
            body.hide_viewport = label not in GUARDS and label != "baked_body"
        writing["mode"] = label if label.startswith("write_") else None
        bpy.context.view_layer.update()

    def run(label, frame_list):
        activate(label)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        obj, buffer = objects[label], buffers[label]
        scene.frame_set(frame_list[0] - 1 if frame_list[0] > 1 else frames)  # warm: relations, drivers
        del handler_samples[:]
        times = []
        for frame in frame_list:
            start = time.perf_counter()
            scene.frame_set(frame)
            obj.evaluated_get(depsgraph).data.vertices.foreach_get("co", buffer)
            times.append(time.perf_counter() - start)
        return times, list(handler_samples)

    # Interleaved in short blocks of frames, the order rotating, so that a change in the machine's
    # load hits every way alike; each repeat covers the whole motion once per way.
    block = config.get("block", 8)
    labels = ["baked", "handler", "drivers", "skinning", "write_tagged", "write_evaluated"]
    if guard is not None:
        labels += [*GUARDS, "baked_body"]
    times_of = {label: [[] for _ in range(config["repeats"])] for label in labels}
    handler_us = []
    turn = 0
    for repeat in range(config["repeats"]):
        for first in range(1, frames + 1, block):
            frame_list = list(range(first, min(frames, first + block - 1) + 1))
            order = labels[turn % len(labels):] + labels[:turn % len(labels)]
            turn += 1
            for label in order:
                times, samples = run(label, frame_list)
                times_of[label][repeat].extend(times)
                if label == "handler":
                    # pre + post of the same frame (the warm-up frame's pair is not kept)
                    handler_us.extend((a + b) * 1e6 for a, b in zip(samples[0::2], samples[1::2]))
    medians = {label: [statistics.median(t) for t in per_repeat] for label, per_repeat in times_of.items()}
    result = {
        "scene": config["scene"], "vertices": len(garment.data.vertices), "faces": len(garment.data.polygons),
        "targets": len(names), "joints": len({t.joint for t in garment.kimono.targets}),
        "frames": frames, "repeats": config["repeats"],
        "handler_us_median": statistics.median(handler_us),
        "handler_us_p95": float(np.percentile(handler_us, 95)),
        "baked_ms_median": statistics.median(medians["baked"]) * 1e3,
    }
    for label in ("handler", "drivers", "skinning", "write_tagged", "write_evaluated"):
        ratios = [m / b for m, b in zip(medians[label], medians["baked"])]
        result[f"{label}_ms_median"] = statistics.median(medians[label]) * 1e3
        result[f"{label}_ratio_vs_baked"] = statistics.median(ratios)
        result[f"{label}_ratio_spread"] = [min(ratios), max(ratios)]  # over repeats: the noise
    result["full_frame_ratio_vs_baked"] = result.pop("handler_ratio_vs_baked")
    if guard is not None:
        result["baked_body_ms_median"] = statistics.median(medians["baked_body"]) * 1e3
        for label in GUARDS:
            ratios = [m / b for m, b in zip(medians[label], medians["baked_body"])]
            result[f"{label}_ms_median"] = statistics.median(medians[label]) * 1e3
            result[f"{label}_ratio_vs_baked_body"] = statistics.median(ratios)
            result[f"{label}_ratio_spread"] = [min(ratios), max(ratios)]
    if config["cloth_frames"]:
        # The simulation steps frame by frame from the cache's start: the first frames, once.
        times, _ = run("cloth", list(range(1, config["cloth_frames"] + 2)))
        result["cloth_ms_median"] = statistics.median(times[1:]) * 1e3
        result["cloth_ratio_vs_baked"] = result["cloth_ms_median"] / result["baked_ms_median"]
        result["cloth_frames"] = config["cloth_frames"]
    stats = native_backend.compile_drivers(copies["drivers"])
    result["drivers"] = stats["drivers"]
    result["driver_properties"] = stats["properties"]
    result["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    result["handler_writes"] = writes[0]
    return result


# ---------------------------------------------------------------------------------------------
# Orchestration (plain Python, one worker process per scene)

def _worker(config):
    done = subprocess.run([sys.executable, "-m", "kimono_lab.bench", "--worker", json.dumps(config)],
                          capture_output=True, text=True)
    lines = [line for line in done.stdout.splitlines() if line.startswith("RESULT ")]
    if not lines:
        raise SystemExit(f"benchmark worker failed for {config}:\n{done.stderr[-3000:]}")
    result = json.loads(lines[-1][len("RESULT "):])
    print(f"  {config['scene']:9} {result['vertices']:>7} v {result['targets']:>4} t {result['joints']:>3} j: "
          f"handler {result['handler_us_median']:.0f} us, frame x{result['full_frame_ratio_vs_baked']:.2f}, "
          f"drivers x{result['drivers_ratio_vs_baked']:.2f}, skinning x{result['skinning_ratio_vs_baked']:.2f}, "
          f"tagged write x{result['write_tagged_ratio_vs_baked']:.2f}, "
          f"evaluated write x{result['write_evaluated_ratio_vs_baked']:.2f}"
          + (f", cloth x{result['cloth_ratio_vs_baked']:.0f}" if "cloth_ratio_vs_baked" in result else "")
          + (f", body guard x{result['guard_all_ratio_vs_baked_body']:.2f} (default: fast) / "
             f"x{result['guard_exact_all_ratio_vs_baked_body']:.2f} (exact) / "
             f"x{result['guard_ratio_vs_baked_body']:.2f} (exact, regions) / x{result['guard_no_rays_ratio_vs_baked_body']:.2f} "
             f"(no ray test) / x{result['guard_body_ratio_vs_baked_body']:.2f} "
             f"(Shrinkwrap on the whole body surface) of baked with the body"
             if "guard_ratio_vs_baked_body" in result else ""),
          file=sys.stderr, flush=True)
    return result


def _write_tables(page_path, results):
    from . import bench_tables

    with open(page_path) as handle:
        page = bench_tables.rewrite(handle.read(), results)  # all of it, before the page is touched
    with open(page_path + ".tmp", "w") as handle:
        handle.write(page)
    os.replace(page_path + ".tmp", page_path)
    print(f"wrote the tables of {page_path}", file=sys.stderr)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=48)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cloth-frames", type=int, default=6, help="cloth simulation frames to time (0: skip)")
    parser.add_argument("--no-scaling", action="store_true", help="only the kimono (or its stand-in)")
    parser.add_argument("--big", action="store_true", help="longer series: 360 targets, 32 joints, 240k vertices")
    parser.add_argument("--out", default=os.path.join(ROOT, "bench", "results.json"))
    parser.add_argument("--docs", default=os.path.join(ROOT, "docs", "benchmark.md"),
                        help="the manual's page whose tables are rewritten from the results")
    parser.add_argument("--tables", action="store_true", help="only rewrite the page's tables from --out, measure nothing")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.tables:
        with open(args.out) as handle:
            _write_tables(args.docs, json.load(handle))
        return
    if args.worker:
        result = measure(json.loads(args.worker))
        print("RESULT " + json.dumps(result), flush=True)
        os._exit(0)  # the bpy wheel can hang or crash in Python's own shutdown

    import bpy  # only for the version

    common = {"frames": args.frames, "repeats": args.repeats}
    started = time.time()
    print("sample kimono:", file=sys.stderr)
    if kimono_complete():
        kimono = _worker({"scene": "kimono", "cloth_frames": args.cloth_frames, **common})
    else:
        print("  the sample kimono's assets are incomplete: using a synthetic stand-in of the same size "
              "(27k faces, 18 targets, 4 joints)", file=sys.stderr)
        kimono = _worker({"scene": "synthetic", "vertices": 27700, "joints": 4, "targets": 18,
                          "cloth_frames": args.cloth_frames, **common})
        kimono["stand_in"] = True
    series = {}
    if not args.no_scaling:
        base = {"scene": "synthetic", "vertices": 15000, "joints": 4, "targets": 18, "cloth_frames": 0, **common}
        steps = {"targets": [18, 60, 180], "joints": [4, 8, 16], "vertices": [15000, 30000, 60000, 120000]}
        if args.big:
            steps = {"targets": [18, 60, 180, 360], "joints": [4, 8, 16, 32], "vertices": [15000, 30000, 60000, 120000, 240000]}
        cache = {}
        for name, values in steps.items():
            print(f"scaling {name}:", file=sys.stderr)
            series[name] = []
            for value in values:
                config = dict(base, **{name: value})
                if name == "joints":
                    config["targets"] = max(config["targets"], 4 * value)  # keep 4+ examples per joint
                signature = json.dumps(config, sort_keys=True)
                if signature not in cache:
                    cache[signature] = _worker(config)
                series[name].append(cache[signature])
    results = {
        "machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                    "system": f"{platform.system()} {platform.release()}", "python": platform.python_version(),
                    "blender": bpy.app.version_string},
        "command": results_io.command("bench.py", sys.argv[1:], drop=("--out",)),
        "kimono": kimono,
        "handler_us_median": kimono["handler_us_median"],
        "handler_us_p95": kimono["handler_us_p95"],
        "full_frame_ratio_vs_baked": kimono["full_frame_ratio_vs_baked"],
        "drivers_ratio_vs_baked": kimono["drivers_ratio_vs_baked"],
        "skinning_only_ratio_vs_baked": kimono["skinning_ratio_vs_baked"],
        "cloth_ratio_vs_baked": kimono.get("cloth_ratio_vs_baked"),
        "scaling": series,
        "seconds": round(time.time() - started, 1),
    }
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as handle:
        json.dump(results, handle, indent=1)
        handle.write("\n")
    print(f"wrote {args.out} in {results['seconds']:.0f} s", file=sys.stderr)
    if not args.no_scaling:
        _write_tables(args.docs, results)
    ok = kimono["full_frame_ratio_vs_baked"] <= LIMIT
    print(f"check: default backend full frame x{kimono['full_frame_ratio_vs_baked']:.2f} of baked "
          f"({'within' if ok else 'OVER'} the {LIMIT}x limit)", file=sys.stderr)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0 if ok else 1)


if __name__ == "__main__":
    main()
