"""Popping and body penetration of the sample kimono over smooth motions, per way of shaping it.

    python scripts/fidelity_motion.py [--out bench/motion.json] [--plot docs/penetration.png]
                                      [--cmu-frames 1:120] [--demo-frames 48] [--replot]

Motions: the demo's T-pose -> A-pose (``kimono_lab.demo_scene`` animate) and CMU clip 01_01
retargeted onto the kimono's armature. Ways: ``skinning``, ``nearest``, ``paper``, ``smooth``,
``smooth_rest`` (see ``scripts/accuracy.py``) and ``fitted`` (mode ``fitted``, power 0.5);
``paper_regions`` and ``smooth_regions``, on a copy of the garment whose regions **Automatic
Regions** has split anew (``kimono.auto_regions``), and ``paper_regions_guard`` the same with the
body guard's defaults (the demo's scene), ``paper_regions_guard_regions`` with the guard on the
joints' regions only; and
with the body guard (``kimono.add_body_guard``): ``paper_guard`` and ``smooth_guard`` (its
default: the whole garment, a Shrinkwrap against the body's exposed skin, then the ray test),
``smooth_guard_regions`` (the joints' regions only), ``smooth_guard_no_rays`` (the Shrinkwrap
alone) and ``smooth_guard_body`` (a Shrinkwrap alone against the whole body surface, buried
skin included). Per frame and way, with live driving off:
the key values the way gives at the evaluated pose, the evaluated garment, and

* **popping**: the largest change of any key value and of any vertex from the previous frame,
  beside what the motion itself moves (the largest joint turn, and the largest vertex step of
  skinning alone);
* **penetration**: garment vertices inside the posed body (distance to the nearest body surface
  point with ``mathutils.bvhtree``, inside where a ray from the vertex leaves the body more
  often than it enters it): how many and how deep. With the guard, each vertex the rays put
  deeper than 2 mm is checked with the exact winding number (``kimono_lab.winding``): rays cast
  through an edge of the body can miss a crossing.
"""
import argparse
import json
import math
import os
import sys
import tempfile
import time

import numpy as np

from . import accuracy

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

WAYS = ("skinning", "nearest", "paper", "smooth", "smooth_rest", "fitted", "paper_regions", "smooth_regions",
        "paper_guard", "smooth_guard", "smooth_guard_regions", "smooth_guard_no_rays", "smooth_guard_body",
        "paper_regions_guard", "paper_regions_guard_regions")
# Played on a copy of the garment whose regions Automatic Regions has split anew
# (choose.choose_regions, in the garment's mode), with its own body guard.
REGION_WAYS = ("paper_regions", "smooth_regions", "paper_regions_guard", "paper_regions_guard_regions")
FITTED_POWER = 0.5  # mode fitted's power for every joint, as scripts/accuracy.py fits it
# With the body guard on: the mode, then body_guard.switch_body_guard's settings: whether the
# guard is limited to the regions, whether it targets the body's exposed skin (the default) or
# the whole body surface, and whether the ray test follows the Shrinkwrap (the default).
GUARDED = {"paper_guard": ("paper", False, True, True), "smooth_guard": ("smooth", False, True, True),
           "smooth_guard_regions": ("smooth", True, True, True),
           "smooth_guard_no_rays": ("smooth", False, True, False),
           "smooth_guard_body": ("smooth", False, False, False),
           "paper_regions_guard": ("paper", False, True, True),
           "paper_regions_guard_regions": ("paper", True, True, True)}
CLIP = os.path.join(REPO, "assets", "mocap", "cmu_01_01.bvh")


GOAL_DEPTH = 0.002  # the goal: no garment vertex deeper in the body than this (metres)
# Metres past each hit before the next cast: skinning squeezes skin into folds a few
# micrometres thick, and a longer step would pass over one side of them.
RAY_NUDGE = 1e-6
# Metres: a hit this close to the last, the same way through the same sheet of skin, is the
# same crossing found again.
SAME_CROSSING = 1e-4
SAME_SHEET = 0.9998  # cosine between the two hits' normals: within about 1 degree


def body_triangles(body, depsgraph):
    """The evaluated body's vertices ``(V, 3)`` and triangles ``(T, 3)``, in body space."""
    return mesh_triangles(body.evaluated_get(depsgraph).data)


def mesh_triangles(mesh):
    """A mesh's vertices ``(V, 3)`` and triangles ``(T, 3)``."""
    mesh.calc_loop_triangles()
    vertices = np.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", vertices)
    triangles = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", triangles)
    return vertices.reshape(-1, 3), triangles.reshape(-1, 3)


def body_surface(body, depsgraph):
    """A BVH over the evaluated body's triangles, in body space."""
    return surface_tree(*body_triangles(body, depsgraph))


def surface_tree(vertices, triangles):
    from mathutils.bvhtree import BVHTree

    return BVHTree.FromPolygons(np.asarray(vertices).tolist(), np.asarray(triangles).tolist(), all_triangles=True)


# Offsets added to a ray's direction: off the axis-aligned edges of a mesh, and apart enough
# that a second and third ray do not graze the same edge as the first.
RAY_SKEWS = ((1e-3, 2e-3, 3e-3), (0.21, -0.13, 0.07), (-0.09, 0.17, -0.23))


def signed_depths(tree, points):
    """Per point its distance to the nearest body surface point, negative inside the body.

    Inside is where the body winds around the point: a ray leaving it crosses the surface
    outward once more than inward (for a clean closed mesh this is the winding number of
    ``kimono_lab.winding``, which the tests check it against). The side of the nearest triangle is
    not used: a bent elbow folds the skin into itself and a hand pushed into the belly
    overlaps it, and there the nearest surface faces either way. A ray through an edge where
    the skin creases (the groin) can miss a crossing, so two rays decide, and a third when
    they disagree."""
    from mathutils import Vector

    out = np.empty(len(points))
    for i, p in enumerate(points):  # analysis only, never per frame in the add-on
        origin = Vector(p)
        away = origin - tree.find_nearest(origin)[0]
        distance = away.length
        away = away.normalized() if distance > 1e-9 else Vector((0.0, 0.0, 1.0))
        votes = [_leaves_more_than_enters(tree, origin, away + Vector(skew)) for skew in RAY_SKEWS[:2]]
        if votes[0] != votes[1]:
            votes.append(_leaves_more_than_enters(tree, origin, away + Vector(RAY_SKEWS[2])))
        out[i] = -distance if sum(votes) * 2 > len(votes) else distance
    return out


def deeper_than_goal(tree, triangles, points):
    """Per point its signed depth (``signed_depths``), whether the rays put it deeper than
    ``GOAL_DEPTH`` inside, and whether the exact winding number of ``triangles`` confirms it
    (checked only for those: it is slow)."""
    depth = signed_depths(tree, points)
    by_rays = depth < -GOAL_DEPTH
    confirmed = by_rays.copy()
    if by_rays.any():
        from .winding import winding_numbers

        confirmed[by_rays] = winding_numbers(points[by_rays], *triangles) > 0.5
    return depth, by_rays, confirmed


def _leaves_more_than_enters(tree, origin, direction):
    direction = direction.normalized()
    crossings, last, last_sign, last_normal = 0, None, 0, None
    for _ in range(256):
        hit, normal, _, _ = tree.ray_cast(origin, direction)
        if hit is None:
            break
        sign = 1 if normal.dot(direction) > 0 else -1
        # A grazing ray finds the surface it just crossed again a few microns on (float32
        # BVH): a hit that close to the last one, the same way through the same sheet, is
        # that crossing. (Leaving one part and entering another can be that close, between
        # two toes, and so can leaving two overlapping parts, where their skins cross.)
        again = (last is not None and sign == last_sign and (hit - last).length <= SAME_CROSSING
                 and normal.dot(last_normal) > SAME_SHEET)
        if not again:
            crossings += sign
            last, last_sign, last_normal = hit, sign, normal
        origin = hit + direction * RAY_NUDGE
    return crossings > 0


def buried_nearest(tree, points):
    """How many of ``points`` have a nearest body surface point that is itself inside the body
    (1 mm either side of it is inside): a fold of skin buried where the body meets itself."""
    from mathutils import Vector

    count = 0
    for p in points:
        location, normal = tree.find_nearest(Vector(p))[:2]
        sides = np.array([location + normal * 0.001, location - normal * 0.001])
        count += bool(np.all(signed_depths(tree, sides) < 0))
    return count


def inside_by_winding(triangles, points):
    """How many of ``points`` (body space) the exact winding number of the body's
    ``triangles`` (``body_triangles``) puts inside it (above one half)."""
    if len(points) == 0:
        return 0
    from .winding import winding_numbers

    return int(np.count_nonzero(winding_numbers(points, *triangles) > 0.5))


def run_motion(label, scene_obj, databases, names, start, end, body, inside_tolerance, twin=None):
    import bpy

    from kimono_addon.blender.drive import pose_reading
    from kimono_addon.core import quaternion

    garment, rig = scene_obj.garment, scene_obj.rig
    count = len(names)
    previous = {w: None for w in WAYS}
    previous_rotation = None
    rows = {w: {"key_step": [], "vertex_step": [], "inside": [], "deepest_mm": [], "ms": [],
                "inside_sleeves": [], "deepest_sleeves_mm": [], "deep_buried_nearest": [],
                "deeper_than_2mm": [], "deeper_than_2mm_by_winding": []} for w in WAYS}
    from kimono_addon.blender import scene_data

    sleeves = scene_data.group_weights(garment, [j.region for j in databases["paper"].joints]).max(axis=1) > 0
    from kimono_addon.blender.guard import body_guard

    guard = garment.modifiers.get(body_guard.GUARD)
    joint_step = []
    guard_state = {}  # object name -> the guard setting last switched to
    frames = list(range(start, end + 1))
    for frame in frames:
        bpy.context.scene.frame_set(frame)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        evaluated_rig = rig.evaluated_get(depsgraph)
        rotations = {j.name: tuple(pose_reading.local_rotation(evaluated_rig, j.bone) or (1.0, 0, 0, 0))
                     for j in databases["paper"].joints}
        if previous_rotation is not None:
            joint_step.append(max(math.degrees(2 * math.sqrt(quaternion.pose_distance(rotations[j], previous_rotation[j])))
                                  for j in rotations))
        previous_rotation = rotations
        # The posed body read once a frame: its BVH for every way, its triangles for the winding check.
        triangles = None if body is None else body_triangles(body, depsgraph)
        surface = None if body is None else surface_tree(*triangles)
        for way in WAYS:
            if way in GUARDED and guard is None or way in REGION_WAYS and twin is None:
                continue
            mode, *settings = GUARDED.get(way, (way.removesuffix("_regions"), False, True, True))
            if guard is not None:
                # One garment guarded at a time (the other's guard off: shared helpers would
                # evaluate it too), each switched only when its setting changes.
                played = twin.garment if way in REGION_WAYS else garment
                for obj in (garment, twin.garment) if twin is not None else (garment,):
                    wanted = (True, *settings) if way in GUARDED and obj is played else (False,)
                    if guard_state.get(obj.name) != wanted:
                        body_guard.switch_body_guard(obj, bpy.data.objects["Body"], wanted[0], *settings)
                        guard_state[obj.name] = wanted
                if way in GUARDED and settings[1]:
                    # In playback the body moves every frame and the exposed skin is rebuilt with
                    # it: rebuild it for each guarded way, so that each pays for it.
                    guard.target.update_tag(refresh={"DATA"})
            r = accuracy.way_ratios(databases, mode, rotations)[:count]
            began = time.perf_counter()
            co = (twin if way in REGION_WAYS else scene_obj).evaluated({n: float(v) for n, v in zip(names, r)})
            rows[way]["ms"].append((time.perf_counter() - began) * 1000.0)
            if previous[way] is not None:
                pr, pco = previous[way]
                rows[way]["key_step"].append(float(np.max(np.abs(r - pr))) if count else 0.0)
                rows[way]["vertex_step"].append(float(np.max(np.linalg.norm(co - pco, axis=1))))
            previous[way] = (r, co)
            if surface is not None:
                world = co @ np.array(garment.matrix_world)[:3, :3].T + np.array(garment.matrix_world)[:3, 3]
                local = (world - np.array(body.matrix_world)[:3, 3]) @ np.linalg.inv(np.array(body.matrix_world)[:3, :3]).T
                depth = signed_depths(surface, local)
                rows[way]["inside"].append(int(np.count_nonzero(depth < -inside_tolerance)))
                rows[way]["deeper_than_2mm"].append(int(np.count_nonzero(depth < -GOAL_DEPTH)))
                rows[way]["deepest_mm"].append(float(max(0.0, -np.min(depth)) * 1000.0))
                rows[way]["inside_sleeves"].append(int(np.count_nonzero(depth[sleeves] < -inside_tolerance)))
                rows[way]["deepest_sleeves_mm"].append(float(max(0.0, -np.min(depth[sleeves])) * 1000.0))
                if way in GUARDED:
                    deep = local[depth < -GOAL_DEPTH]
                    rows[way]["deep_buried_nearest"].append(buried_nearest(surface, deep))
                    rows[way]["deeper_than_2mm_by_winding"].append(inside_by_winding(triangles, deep))
        print(f"{label} frame {frame}/{end}", file=sys.stderr, flush=True)
    summary = {}
    skin_steps = rows["skinning"]["vertex_step"]
    for way in WAYS:
        k, v = rows[way]["key_step"], rows[way]["vertex_step"]
        if not rows[way]["ms"]:
            continue
        entry = {
            "max_key_step": max(k) if k else 0.0, "max_key_step_frame": frames[1 + int(np.argmax(k))] if k else None,
            "max_vertex_step_mm": max(v) * 1000.0 if v else 0.0,
            "max_vertex_step_frame": frames[1 + int(np.argmax(v))] if v else None,
            "max_vertex_step_over_skinning": float(max(np.array(v) / np.maximum(skin_steps, 1e-9))) if v else 0.0,
            "key_jumps": [{"frame": frames[1 + i], "step": s} for i, s in enumerate(k) if s > 0.1],
            "median_update_ms": float(np.median(rows[way]["ms"])),
            # The key step per degree of the largest joint turn that frame: bounded for a
            # continuous way, unbounded where a ratio jumps.
            "max_key_step_per_deg": float(max(np.array(k) / np.maximum(joint_step, 1e-6))) if k else 0.0,
        }
        if rows[way]["inside"]:
            entry.update({"max_inside": max(rows[way]["inside"]), "max_depth_mm": max(rows[way]["deepest_mm"]),
                          "mean_inside": float(np.mean(rows[way]["inside"])),
                          "max_inside_sleeves": max(rows[way]["inside_sleeves"]),
                          "max_depth_sleeves_mm": max(rows[way]["deepest_sleeves_mm"]),
                          "max_depth_sleeves_frame": frames[int(np.argmax(rows[way]["deepest_sleeves_mm"]))]})
            deep = rows[way]["deeper_than_2mm"]
            entry.update({"max_deeper_than_2mm": max(deep), "frames_deeper_than_2mm": int(np.count_nonzero(deep)),
                          "deeper_than_2mm_total": int(sum(deep))})
        if rows[way]["deep_buried_nearest"]:
            entry["deeper_than_2mm_with_buried_nearest"] = int(sum(rows[way]["deep_buried_nearest"]))
            by_winding = rows[way]["deeper_than_2mm_by_winding"]
            entry.update({"deeper_than_2mm_by_winding_total": int(sum(by_winding)),
                          "max_deeper_than_2mm_by_winding": max(by_winding),
                          "frames_deeper_than_2mm_by_winding": int(np.count_nonzero(by_winding))})
        summary[way] = entry
    return {"frames": [start, end], "max_joint_step_deg": max(joint_step) if joint_step else 0.0,
            "max_skinning_vertex_step_mm": max(skin_steps) * 1000.0 if skin_steps else 0.0,
            "summary": summary, "per_frame": rows, "joint_step_deg": joint_step}


def key_refinement(rig, databases, names, start, end, divisions=(1, 4, 16)):
    """The largest key step per way when the motion is sampled 1, 4 and 16 times per frame: a
    continuous way's largest step shrinks with the sampling step, a jump keeps its size."""
    import bpy

    from kimono_addon.blender.drive import pose_reading

    result = {}
    for n in divisions:
        times = np.arange(start * n, end * n + 1) / n
        previous, steps = None, {w: 0.0 for w in databases}
        where = {w: None for w in databases}
        for t in times:
            bpy.context.scene.frame_set(int(math.floor(t)), subframe=float(t - math.floor(t)))
            evaluated = rig.evaluated_get(bpy.context.evaluated_depsgraph_get())
            rotations = {j.name: tuple(pose_reading.local_rotation(evaluated, j.bone) or (1.0, 0, 0, 0))
                         for j in databases["paper"].joints}
            values = {w: accuracy.way_ratios(databases, w, rotations)[:len(names)] for w in databases}
            if previous is not None:
                for w in databases:
                    step = float(np.max(np.abs(values[w] - previous[w])))
                    if step > steps[w]:
                        steps[w], where[w] = step, round(float(t), 4)
            previous = values
        result[str(n)] = {w: {"max_key_step": steps[w], "at_frame": where[w]} for w in databases}
    return result


def plot(path, results):
    """Per motion: the deepest garment vertex per frame without the guard and with it (where
    the 2 mm goal is read), and the largest key step."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    fig, axes = plt.subplots(3, len(results), figsize=(6.6 * len(results), 9.0), dpi=80, squeeze=False)
    for col, (label, res) in enumerate(results.items()):
        frames = np.arange(res["frames"][0], res["frames"][1] + 1)
        for way in WAYS:
            rows = res["per_frame"][way]
            if rows["deepest_mm"] and way != "nearest":
                default = way in ("paper_guard", "smooth_guard")  # on top: the guard's defaults
                axes[1 if way in GUARDED else 0][col].plot(frames, rows["deepest_mm"], label=way,
                                                          lw=1.6 if default else 1, zorder=3 if default else 2)
            # The _regions ways have their modes' key values: drawn once.
            if rows["key_step"] and way not in GUARDED and way not in REGION_WAYS and way != "skinning":
                axes[2][col].plot(frames[1:], rows["key_step"], label=way, lw=1)
        axes[0][col].set_title(f"{label}: deepest garment vertex inside the body", fontsize=9)
        axes[1][col].set_title(f"{label}: the same with the body guard (dotted: the 2 mm goal)", fontsize=9)
        axes[1][col].set_yscale("symlog", linthresh=2.0)  # linear up to the goal, so 0-3 mm shows beside 100
        # Ticks a reader can read on that scale: millimetres, not powers of ten.
        axes[1][col].yaxis.set_major_locator(FixedLocator([0, 1, 2, 5, 10, 20, 50, 100]))
        axes[1][col].yaxis.set_major_formatter(ScalarFormatter())
        axes[1][col].yaxis.set_minor_formatter(NullFormatter())
        axes[1][col].set_ylim(-0.2, 150)
        axes[2][col].set_title(f"{label}: largest key-value change from the previous frame", fontsize=9)
        axes[2][col].set_xlabel("frame")
        axes[2][col].set_ylabel("key step")
        for row in (0, 1):
            axes[row][col].set_ylabel("depth (mm)")
            axes[row][col].axhline(2.0, color="k", lw=0.5, ls=":")
        for row in (0, 1, 2):
            axes[row][col].set_xlim(frames[0], frames[-1])
            if col == len(results) - 1:  # one legend a row, beside the plots, not over the data
                axes[row][col].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def region_twin(scene_obj):
    """A copy of the garment (keys, regions, armature, body guard and settings with it) whose
    regions **Automatic Regions** splits anew, as a ``played_scene``, and the fit's scores. Left
    shown: it is evaluated again only when its own keys or guard change."""
    import bpy

    from kimono_addon.blender.fit import choose

    garment = scene_obj.garment
    twin_obj = garment.copy()
    twin_obj.data = garment.data.copy()
    twin_obj.name = f"{garment.name} Regions"
    bpy.context.scene.collection.objects.link(twin_obj)
    chosen = choose.choose_regions(twin_obj)
    print("automatic regions on the copy: " + choose.describe_regions(chosen), file=sys.stderr)
    return played_scene(twin_obj), {k: v for k, v in chosen.items() if k != "weights"}


def played_scene(garment):
    """``garment`` as an ``accuracy.Scene`` that keeps the scene's animation (live driving off)."""
    import bpy

    scene_obj = accuracy.Scene.__new__(accuracy.Scene)
    scene_obj.bpy, scene_obj.garment = bpy, garment
    garment.kimono.enabled = False
    scene_obj.rig = garment.kimono.armature
    scene_obj.keys = garment.data.shape_keys.key_blocks
    scene_obj.count = len(garment.data.vertices)
    return scene_obj


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.join(REPO, "bench", "motion.json"))
    parser.add_argument("--plot", default=os.path.join(REPO, "docs", "penetration.png"))
    parser.add_argument("--demo-frames", type=int, default=48)
    parser.add_argument("--cmu-frames", default="2:121",
                        help="frames of the clip (frame 1 is the clip's reference pose, 136 deg from frame 2)")
    parser.add_argument("--no-guard", action="store_true", help="leave out the body guard ways")
    parser.add_argument("--guard-offset", type=float, default=0.003)
    parser.add_argument("--no-penetration", action="store_true")
    parser.add_argument("--inside-tolerance", type=float, default=0.0, help="metres below the surface still counted outside")
    parser.add_argument("--replot", action="store_true", help="only draw --plot again from the --out of an earlier run")
    args = parser.parse_args(argv)
    if args.replot:
        with open(args.out) as f:
            plot(args.plot, json.load(f)["motions"])
        return 0

    import bpy

    from kimono_addon.blender import garment as garment_model
    from kimono_addon.blender.pipeline import motion, scene
    from kimono_addon.core.database import Database

    from . import demo_scene, fits

    scene.ensure_registered()
    started = time.perf_counter()
    results = {}
    with tempfile.TemporaryDirectory() as directory:
        blend = accuracy.build_scene(directory)
        for label in ("t_to_a", "cmu_01_01"):
            bpy.ops.wm.open_mainfile(filepath=blend)
            if label == "t_to_a":
                demo_scene.animate(args.demo_frames)
                start, end = 1, args.demo_frames
            else:
                if not os.path.isfile(CLIP):
                    print(f"missing {CLIP}: skipped", file=sys.stderr)
                    continue
                garment = bpy.data.objects["Kimono"]
                motion.retarget_bvh(CLIP, None, [garment], args.cmu_frames)
                start, end = scene.frame_range(args.cmu_frames, bpy.context.scene)[:2]
            scene_obj = played_scene(bpy.data.objects["Kimono"])
            base_db = garment_model.database_of(scene_obj.garment)
            databases = {m: Database(base_db.joints, base_db.targets, m, "nearest") for m in ("paper", "smooth")}
            databases["nearest"] = fits.nearest_only(databases["paper"])
            databases["smooth_rest"] = fits.with_rest_examples(databases["smooth"])
            databases["fitted"] = fits.with_power(databases["smooth"], FITTED_POWER)
            body = None if args.no_penetration else bpy.data.objects.get("Body")
            if not args.no_guard:
                from kimono_addon.blender.guard import body_guard

                body_guard.add_body_guard(scene_obj.garment, bpy.data.objects["Body"], args.guard_offset, regions_only=True,
                                          viewport="EXACT")
            if body is not None:
                for obj in bpy.context.scene.objects:
                    if obj.type == "MESH" and obj is not body and obj is not scene_obj.garment:
                        obj.hide_viewport = True
            twin, fitted_regions = region_twin(scene_obj)
            results[label] = run_motion(label, scene_obj, databases, [t.name for t in base_db.targets],
                                        start, end, body, args.inside_tolerance, twin)
            results[label]["auto_regions"] = fitted_regions
            results[label]["key_step_by_sampling"] = key_refinement(
                scene_obj.rig, databases, [t.name for t in base_db.targets], start, end)
    out = {"command": "python scripts/fidelity_motion.py", "blender": bpy.app.version_string,
           "inside_tolerance_mm": args.inside_tolerance * 1000.0, "guard_offset_mm": args.guard_offset * 1000.0,
           "motions": results, "seconds": round(time.perf_counter() - started, 1)}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    for label, res in results.items():
        print(f"## {label} frames {res['frames']}: largest joint turn per frame {res['max_joint_step_deg']:.2f} deg, "
              f"skinning's largest vertex step {res['max_skinning_vertex_step_mm']:.1f} mm")
        print("| way | max key step (frame) | per joint degree | max vertex step mm (frame) | vs skinning's step "
              "| inside: garment / sleeves | deepest mm: garment / sleeves | update ms |")
        print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        for way, s in res["summary"].items():
            print(f"| {way} | {s['max_key_step']:.3f} ({s['max_key_step_frame']}) | {s['max_key_step_per_deg']:.3f} | "
                  f"{s['max_vertex_step_mm']:.1f} ({s['max_vertex_step_frame']}) | {s['max_vertex_step_over_skinning']:.2f} | "
                  f"{s.get('max_inside', '–')} / {s.get('max_inside_sleeves', '–')} | "
                  f"{s.get('max_depth_mm', float('nan')):.1f} / {s.get('max_depth_sleeves_mm', float('nan')):.1f} | "
                  f"{s['median_update_ms']:.1f} |")
        for way, s in res["summary"].items():
            if "max_deeper_than_2mm" in s:
                print(f"{way}: deeper than 2 mm in {s['frames_deeper_than_2mm']} frames, at most "
                      f"{s['max_deeper_than_2mm']} vertices a frame"
                      + (f"; {s['deeper_than_2mm_with_buried_nearest']} of all {s['deeper_than_2mm_total']} "
                         "such vertex-frames have a buried nearest body point"
                         if "deeper_than_2mm_with_buried_nearest" in s else ""))
        print("largest key step when sampled 1 / 4 / 16 times per frame: " + "; ".join(
            f"{w} " + " / ".join(f"{res['key_step_by_sampling'][n][w]['max_key_step']:.3f}" for n in ("1", "4", "16"))
            for w in res["key_step_by_sampling"]["1"]))
    if args.plot and results:
        plot(args.plot, results)
    print(f"wrote {args.out} in {out['seconds']} s")
    return 0


if __name__ == "__main__":
    from kimono_addon.blender.process import exit_process

    exit_process(main())
