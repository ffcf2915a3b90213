"""Measured accuracy of every way of shaping the sample kimono, against cloth-simulated shapes.

    python scripts/accuracy.py [--out bench/accuracy.json] [--heatmap docs/accuracy_heatmap.png]

Three sets of ground truth, none of which the prediction has seen:

* **validation**: the poses of ``assets/kimono/validation.json`` (both arms, elbows bent; not in
  the database), and apart from them the rest T-pose (``t_pose``), whose truth is the draped
  base mesh;
* **real**: the poses of ``assets/kimono/validation_real.json``, frames of real capture (the
  four arm bones as ``evaluate`` reads them), simulated the same way;
* **leave-one-out**: each of the manifest's targets, predicted at its own pose by the database
  without it (its key held at 0).

Ways: ``skinning`` (every key 0), ``nearest`` (each joint's nearest example alone), ``paper``,
``smooth``, ``nearest_swing_twist``, ``paper_swing_twist`` and ``smooth_swing_twist`` (the same
with every joint's distance ``swing_twist`` at ``SWING_TWIST_WEIGHT``; ``paper_swing_twist_cv``
on the real poses: the weight of ``TWIST_WEIGHTS`` best on the other real poses), ``paper`` and
``smooth`` with the thresholds ``kimono_addon.core.fidelity.auto_thresholds`` picks
(``paper_auto``, ``smooth_auto``), and ``smooth_rest``: ``smooth`` with the rest pose added to
every joint as a 0th example whose shape is the base mesh (a measured what-if, not a mode).
``fitted_cv``: mode ``fitted`` (shape-aware: the rest pose as an example), each joint's Shepard
power (0.25-4, by coordinate descent: ``fits.fit_powers``) chosen on the other validation
poses by their sleeves' error, measured on the pose left out; ``fitted_one_cv`` the same with
one power for every joint; ``fitted_auto`` with the powers the add-on's **Automatic Powers**
picks (``fidelity.auto_powers``: leave-one-out over the targets in key space, no validation
shape seen). Two measured what-ifs for the shape-aware ratios (``WHAT_IFS``, both fitted like
``fitted_auto``, by leave-one-out over the targets in key space: ``kimono_lab.kernels``):
``rbf_loo``, Gaussian RBF interpolation per joint with the rest pose as example 0, its width and
regularisation chosen per joint; ``fitted_scales``, mode ``fitted`` at power 0.5 on every joint
(the power ``fitted_one_cv`` settles on) with a scale per example on its pose difference, chosen
by coordinate descent. ``paper_regions`` and ``smooth_regions``: ``paper`` and ``smooth`` with
the regions **Automatic Regions** gives (``fidelity.auto_regions``: where regions overlap, each
vertex's weight split anew between the joints by leave-one-out over the targets in key space, no
validation shape seen); ``paper_regions_free`` is a what-if: the same fit with each joint's
weight free in [0, 1] where regions overlap, no longer summing to at most 1
(``keep_totals=False``). On the leave-one-out set these fits (and ``fitted_auto``'s) have seen the
held-out target, so their leave-one-out figures flatter them. For leave-one-out also ``own``: the
held-out target's own key alone, the floor any ratios can reach with keys limited to their
regions. Errors are per-vertex distances in mm on the evaluated garment (Armature modifier
after the keys), over the sleeves (vertices with a joint-region weight > 0) and over the whole
garment.

At a fixed pose the evaluated garment is linear in the key values (relative keys, then linear
blend skinning), so per pose the script evaluates Blender once with every key at 0 and once per
key at 1, and forms each way's shape from those (checked against a direct evaluation of one
way at one pose, reported as ``superposition_check_mm``); it is linear in each key's region
weight as well, so the ``_regions`` ways scale each key's column by its joint's new weight over
the old (checked the same way with the new regions written, ``regions_check_mm``). Validation shapes still missing are
listed under ``missing`` and skipped.
"""
import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

ASSETS = os.path.join(REPO, "assets", "kimono")
WAYS = ("skinning", "nearest", "paper", "smooth", "paper_auto", "smooth_auto", "smooth_rest",
        "nearest_swing_twist", "paper_swing_twist", "smooth_swing_twist")
# Distance swing_twist on every joint: the ways above at SWING_TWIST_WEIGHT, and the paper's
# ratios at each of TWIST_WEIGHTS (the sweep the sample's setting is read off), and
# ``paper_swing_twist_cv``: per real pose, the weight best on the other real poses.
TWIST_WEIGHTS = (0.0, 0.05, 0.1, 0.25, 0.5, 1.0)
SWING_TWIST_WEIGHT = 0.1
SETS = ("t_pose", "validation", "real", "leave_one_out")
FITTED = ("fitted_cv", "fitted_one_cv", "fitted_auto")  # mode fitted: see the docstring
WHAT_IFS = ("rbf_loo", "fitted_scales")  # kimono_lab.kernels: see the docstring
# fidelity.auto_regions: the ratios' mode, and whether the fit keeps each vertex's total (see the docstring)
REGION_WAYS = {"paper_regions": ("paper", True), "smooth_regions": ("smooth", True),
               "paper_regions_free": ("paper", False)}
SCALES_POWER = 0.5  # fitted_scales' power on every joint


def build_scene(directory, manifest=os.path.join(ASSETS, "manifest.json")):
    """The sample kimono built from ``manifest`` (the sample's by default) into ``directory``."""
    from kimono_addon.blender.pipeline import build

    out = os.path.join(directory, "kimono.blend")
    build.build("Kimono", manifest, os.path.join(ASSETS, "base.blend"), out, overwrite=True)
    return out


def sleeves_of(weights):
    """The vertices any joint's region weighs (bool mask): where the errors are measured."""
    sleeves = np.zeros(len(next(iter(weights.values()))), dtype=bool)
    for w in weights.values():
        sleeves |= w > 0
    return sleeves


class Scene:
    """The built kimono scene, posed by hand and evaluated with live driving off."""

    def __init__(self, garment_name="Kimono"):
        import bpy

        self.bpy = bpy
        self.garment = bpy.data.objects[garment_name]
        self.garment.kimono.enabled = False
        self.rig = self.garment.kimono.armature
        if self.rig.animation_data is not None:
            self.rig.animation_data.action = None
        for bone in self.rig.pose.bones:
            bone.rotation_mode = "QUATERNION"
        self.keys = self.garment.data.shape_keys.key_blocks
        self.count = len(self.garment.data.vertices)

    def rest_space(self, database):
        """Rest-space key offsets ``(K, V, 3)`` in database order, and each joint's region weights."""
        basis = self._co(self.keys[0])
        deltas = np.stack([self._co(self.keys[t.name]) - basis for t in database.targets])
        weights = {j.name: np.zeros(self.count) for j in database.joints}
        by_group = {}
        for joint in database.joints:
            group = self.garment.vertex_groups.get(joint.region)
            if group is not None:
                by_group.setdefault(group.index, []).append(joint.name)
        for v in self.garment.data.vertices:  # once per run, not per frame
            for g in v.groups:
                for name in by_group.get(g.group, ()):
                    weights[name][v.index] = g.weight
        return basis, deltas, weights

    def _co(self, block):
        co = np.empty(self.count * 3, dtype=np.float32)
        block.data.foreach_get("co", co)
        return co.reshape(-1, 3).astype(float)

    def pose(self, bones):
        for bone in self.rig.pose.bones:
            q = bones.get(bone.name)
            bone.rotation_quaternion = q if q is not None else (1.0, 0.0, 0.0, 0.0)

    def evaluated(self, values):
        """The evaluated garment with the key values ``{name: value}`` (others 0)."""
        for block in self.keys[1:]:
            block.value = values.get(block.name, 0.0)
        self.bpy.context.view_layer.update()
        depsgraph = self.bpy.context.evaluated_depsgraph_get()
        mesh = self.garment.evaluated_get(depsgraph).data
        co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", co)
        return co.reshape(-1, 3).astype(float)

    def columns(self, database):
        """At the current pose: the garment with every key 0, and each key's change at 1."""
        base = self.evaluated({})
        cols = np.stack([self.evaluated({t.name: 1.0}) - base for t in database.targets])
        return base, cols


def read_truth(path):
    from kimono_addon.core import obj_io

    return obj_io.to_blender_axes(obj_io.read_obj(path).positions, "Y")


def joint_rotations(database, bones):
    return {j.name: tuple(bones.get(j.bone, (1.0, 0.0, 0.0, 0.0))) for j in database.joints}


def way_ratios(databases, way, rotations, held_out=None):
    from kimono_addon.core import fidelity

    if way == "skinning":
        return np.zeros(len(databases["paper"].targets))
    database = databases[way]
    count = len(databases["paper"].targets)
    if held_out is None:
        return database.evaluate(rotations).ratios[:count]
    return fidelity.ratios_without(database, held_out, rotations)[:count]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.join(REPO, "bench", "accuracy.json"))
    parser.add_argument("--heatmap", default=os.path.join(REPO, "docs", "accuracy_heatmap.png"),
                        help="PNG of the error on the garment per way at one validation pose ('' for none)")
    parser.add_argument("--heatmap-pose", default="V4_A45_E30")
    parser.add_argument("--blend", help="an already built kimono scene (default: build one from the assets)")
    args = parser.parse_args(argv)

    import bpy

    from kimono_addon.blender import garment as garment_model
    from kimono_addon.blender.pipeline import scene
    from kimono_addon.core import fidelity

    from . import fits, kernels

    scene.ensure_registered()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as directory:
        blend = args.blend or build_scene(directory)
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(blend))
        scene = Scene()
        base_db = garment_model.database_of(scene.garment)
        from kimono_addon.core.database import Database

        basis, deltas, weights = scene.rest_space(base_db)
        sleeves = sleeves_of(weights)
        databases = {}
        for mode in ("paper", "smooth"):
            databases[mode] = Database(base_db.joints, base_db.targets, mode, "nearest")
        databases["nearest"] = fits.nearest_only(databases["paper"])
        for mode in ("paper", "smooth"):
            databases[f"{mode}_swing_twist"] = fits.with_swing_twist(databases[mode], SWING_TWIST_WEIGHT)
        databases["nearest_swing_twist"] = fits.nearest_only(databases["paper_swing_twist"])
        sweep_dbs = {w: fits.with_swing_twist(databases["paper"], w) for w in TWIST_WEIGHTS}
        sweep = {}  # (set, pose) -> {weight: per-vertex errors}
        chosen = {}
        for mode in ("paper", "smooth"):
            picked = fidelity.auto_thresholds(databases[mode], deltas, weights)
            chosen[mode] = picked
            databases[f"{mode}_auto"] = fidelity.with_thresholds(
                databases[mode], {j: v["threshold"] for j, v in picked.items()})

        databases["smooth_rest"] = fits.with_rest_examples(databases["smooth"])
        rbf_fit = kernels.fit_rbf(base_db, deltas, weights)
        rbf_params = {j: (c["width"], c["regularisation"]) for j, c in rbf_fit.items()}
        scales, scales_fit = kernels.fit_scales(base_db, deltas, weights, SCALES_POWER)
        what_ifs = {  # (rotations, held-out target or None) -> ratios
            "rbf_loo": lambda rotations, k: kernels.rbf_database_ratios(base_db, rotations, rbf_params, k),
            "fitted_scales": lambda rotations, k: kernels.scaled_database_ratios(base_db, rotations, scales,
                                                                                 SCALES_POWER, k),
        }
        auto_regions = {way: fidelity.auto_regions(databases[mode], deltas, weights, keep_totals=keep)
                        for way, (mode, keep) in REGION_WAYS.items()}
        region_scales = {way: key_region_scales(base_db, weights, fit["weights"]) for way, fit in auto_regions.items()}
        cases, missing = [], []
        validation_path = os.path.join(ASSETS, "validation.json")
        validation = (json.load(open(validation_path)) if os.path.isfile(validation_path)
                      else {"rest_shape": "kimono_rest.obj.gz", "poses": []})
        if not os.path.isfile(validation_path):
            missing.append("validation.json")
        manifest = json.load(open(os.path.join(ASSETS, "manifest.json")))
        cases.append(("t_pose", "T_rest", {}, read_truth(os.path.join(ASSETS, validation["rest_shape"])), None))
        for pose in validation["poses"]:
            path = os.path.join(ASSETS, pose["shape"])
            if not os.path.isfile(path):
                missing.append(pose["name"])
                continue
            bones = {b: tuple(r["quaternion"]) for b, r in pose["pose"].items()}
            cases.append(("validation", pose["name"], bones, read_truth(path), None))
        real_path = os.path.join(ASSETS, "validation_real.json")
        for pose in (json.load(open(real_path))["poses"] if os.path.isfile(real_path) else []):
            path = os.path.join(ASSETS, pose["shape"])
            if not os.path.isfile(path):
                missing.append(pose["name"])
                continue
            bones = {b: tuple(r["quaternion"]) for b, r in pose["pose"].items()}
            cases.append(("real", pose["name"], bones, read_truth(path), None))
        names = [t.name for t in base_db.targets]
        for entry in manifest["targets"]:
            bones = {b: tuple(r["quaternion"]) for b, r in entry.get("pose", {}).items()}
            joint_bone = next(j.bone for j in base_db.joints if j.name == entry["joint"])
            bones.setdefault(joint_bone, tuple(entry["rotation"]["quaternion"]))
            cases.append(("leave_one_out", entry["name"], bones, read_truth(os.path.join(ASSETS, entry["shape"])),
                          names.index(entry["name"])))

        errors = {s: {w: [] for w in WAYS + FITTED + WHAT_IFS + tuple(REGION_WAYS) + ("own", "paper_swing_twist_cv")}
                  for s in SETS}
        fitted_dbs = {p: fits.with_power(databases["smooth"], p) for p in fidelity.POWERS}
        stored = {}  # (set, pose) -> (base, columns, truth, ratios by power): for the shape-aware fit
        per_pose = []
        heat = None
        check = None
        for set_name, name, bones, truth, held_out in cases:
            scene.pose(bones)
            base, cols = scene.columns(base_db)
            rotations = joint_rotations(base_db, bones)
            row = {"set": set_name, "pose": name, "ways": {}}
            for way in WAYS + WHAT_IFS + tuple(REGION_WAYS) + (("own",) if held_out is not None else ()):
                if way == "own":
                    r = np.eye(len(names))[held_out]
                elif way in what_ifs:
                    r = what_ifs[way](rotations, held_out)
                elif way in region_scales:
                    r = way_ratios(databases, REGION_WAYS[way][0], rotations, held_out)
                else:
                    r = way_ratios(databases, way, rotations, held_out)
                way_cols = cols * region_scales[way][:, :, None] if way in region_scales else cols
                e = fidelity.vertex_errors(fidelity.blend(base, way_cols, r), truth)
                errors[set_name][way].append(e)
                row["ways"][way] = {"sleeves": fidelity.error_stats(e, sleeves), "garment": fidelity.error_stats(e),
                                    "ratios": {n: round(float(v), 4) for n, v in zip(names, r) if v}}
                if name == args.heatmap_pose:
                    heat = heat or {}
                    heat[way] = e
            if held_out is None:
                sweep[(set_name, name)] = {w: fidelity.vertex_errors(fidelity.blend(base, cols, db.evaluate(rotations).ratios),
                                                                     truth) for w, db in sweep_dbs.items()}
            ratios_by_power = {power: (fidelity.ratios_without(fitted_dbs[power], held_out, rotations) if held_out is not None
                                       else fitted_dbs[power].evaluate(rotations).ratios) for power in fidelity.POWERS}
            stored[(set_name, name)] = (base, np.asarray(cols, dtype=np.float32), truth, ratios_by_power)
            if check is None and set_name == "validation" and bones:
                r = way_ratios(databases, "paper", rotations)
                direct = scene.evaluated({n: float(v) for n, v in zip(names, r)})
                check = float(np.max(fidelity.vertex_errors(direct, fidelity.blend(base, cols, r))) * 1000.0)
            per_pose.append(row)
            print(f"{set_name:13s} {name:18s} " + " ".join(
                f"{w}={row['ways'][w]['sleeves']['mean']:.1f}" for w in WAYS + WHAT_IFS + tuple(REGION_WAYS)),
                file=sys.stderr, flush=True)
        regions_check = check_regions(scene, base_db, databases, cases, stored, auto_regions["paper_regions"], region_scales)

        # Shape-aware fit: mode fitted's power per joint, chosen to minimise the sleeves' mean error
        # on the other validation poses, then used on the pose left out (cross-validation over
        # poses); leave-one-out and the T-pose use the powers fitted on all of them.
        names_v = [c[1] for c in cases if c[0] == "validation"]
        joint_of = [t.joint for t in base_db.targets]

        def fit(poses, sweeps):
            return fits.fit_powers([stored[("validation", n)] for n in poses], joint_of, fidelity.POWERS, sleeves, sweeps)

        def fitted_errors(key, powers):
            base, cols, truth, by_power = stored[key]
            return fidelity.vertex_errors(fidelity.blend(base, cols, fits.combine_powers(by_power, joint_of, powers)), truth)

        fitted_powers, overall = {}, {}
        for way, sweeps in (("fitted_cv", 2), ("fitted_one_cv", 0)):  # per joint, and one power for all
            fitted_powers[way] = {}
            for n in names_v:
                fitted_powers[way][n] = fit([m for m in names_v if m != n] or names_v, sweeps)
                errors["validation"][way].append(fitted_errors(("validation", n), fitted_powers[way][n]))
            overall[way] = fit(names_v, sweeps) if names_v else {j.name: 2.0 for j in base_db.joints}
            for c in cases:
                if c[0] != "validation":
                    errors[c[0]][way].append(fitted_errors((c[0], c[1]), overall[way]))
        # The twist weight per real pose, chosen on the others (cross-validation over poses).
        names_r = [c[1] for c in cases if c[0] == "real"]
        twist_cv = {}
        for n in names_r:
            others = [m for m in names_r if m != n] or names_r
            twist_cv[n] = min(TWIST_WEIGHTS, key=lambda w: np.mean([np.mean(sweep[("real", m)][w][sleeves]) for m in others]))
            errors["real"]["paper_swing_twist_cv"].append(sweep[("real", n)][twist_cv[n]])
        twist_scores = {s: {str(w): float(np.mean([np.mean(sweep[(s, n)][w][sleeves]) for n in ns])) * 1000.0
                            for w in TWIST_WEIGHTS}
                        for s, ns in (("validation", names_v), ("real", names_r)) if ns}
        auto_powers = fidelity.auto_powers(databases["smooth"], deltas, weights)
        fitted_powers["fitted_auto"] = {j: c["power"] for j, c in auto_powers.items()}
        for c in cases:
            errors[c[0]]["fitted_auto"].append(fitted_errors((c[0], c[1]), fitted_powers["fitted_auto"]))
        if heat is not None and ("validation", args.heatmap_pose) in stored:
            for way in FITTED:
                powers = fitted_powers[way]
                heat[way] = fitted_errors(("validation", args.heatmap_pose), powers.get(args.heatmap_pose, powers))
        power_scores = {str(p): float(np.mean([np.mean(fitted_errors(("validation", n), dict.fromkeys(joint_of, p))[sleeves])
                                               for n in names_v])) * 1000.0 for p in fidelity.POWERS} if names_v else {}
        summary = {s: {w: {"sleeves": fits.pooled_stats(errors[s][w], sleeves),
                           "garment": fits.pooled_stats(errors[s][w])} for w in errors[s] if errors[s][w]}
                   for s in errors}
        rest_row = per_pose[0]
        result = {
            "command": "python scripts/accuracy.py",
            "blender": bpy.app.version_string,
            "garment": {"vertices": scene.count, "sleeve_vertices": int(np.count_nonzero(sleeves)),
                        "targets": len(names)},
            "units": "mm, per-vertex distance on the evaluated garment",
            "missing_validation_shapes": missing,
            "validation_poses": [c[1] for c in cases if c[0] == "validation"],
            "real_poses": names_r,
        "sets": {"t_pose": "the rest T-pose, truth the draped base mesh (kimono_rest.obj.gz)",
                 "validation": "validation.json poses present, not in the database",
                 "real": "validation_real.json poses: frames of real capture, not in the database",
                 "leave_one_out": "each target predicted by the database without it, at its own pose "
                                  "(fitted_auto, rbf_loo, fitted_scales and the _regions ways fitted on all "
                                  "targets, it included)"},
            "superposition_check_mm": check,
            "regions_check_mm": regions_check,
            "auto_regions": {m: {k: v for k, v in fit.items() if k != "weights"} for m, fit in auto_regions.items()},
            "fitted": {"powers_tried": list(fidelity.POWERS), "validation_sleeve_mean_mm_by_power": power_scores,
                       "power_per_held_out_pose": fitted_powers, "power_on_all_validation": overall,
                       "auto_powers": auto_powers},
            "what_ifs": {
                "rbf_loo": {"regularisations_tried": list(kernels.RBF_REGULARISATIONS),
                            "widths_tried": {j.name: kernels.rbf_widths(base_db, j.name).tolist()
                                             for j in base_db.joints if rbf_fit[j.name]["error_mm"] is not None},
                            "per_joint": rbf_fit},
                "fitted_scales": {"power": SCALES_POWER, "candidates": list(kernels.SCALES),
                                  "sweeps": kernels.SCALE_SWEEPS,
                                  "scales": {n: float(v) for n, v in zip(names, scales)}, "per_joint": scales_fit},
            },
            "swing_twist": {"weights_tried": list(TWIST_WEIGHTS), "weight_of_the_ways": SWING_TWIST_WEIGHT,
                            "paper_sleeve_mean_mm_by_weight": twist_scores, "weight_per_held_out_real_pose": twist_cv},
            "thresholds": {"manifest": {j.name: j.threshold for j in base_db.joints},
                           "auto": {m: chosen[m] for m in chosen}},
            "summary": summary,
            "t_pose": rest_row,
            "per_pose": per_pose,
            "seconds": round(time.perf_counter() - started, 1),
        }
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        with open(args.out, "w") as f:
            json.dump(result, f, indent=1)
        print(markdown_table(result))
        if args.heatmap and heat:
            write_heatmap(args.heatmap, basis, heat, args.heatmap_pose, sleeves)
        print(f"wrote {args.out} in {result['seconds']} s; missing validation shapes: {', '.join(missing) or 'none'}")
    return 0


def key_region_scales(database, weights, new_weights):
    """(K, V) per key: its joint's new region weight over the old (0 where the old is 0)."""
    return np.array([np.divide(new_weights[t.joint], weights[t.joint], out=np.zeros(len(weights[t.joint])),
                               where=weights[t.joint] > 0) for t in database.targets])


def check_regions(scene, database, databases, cases, stored, fit, region_scales):
    """mm: ``paper_regions`` at the first validation pose, evaluated by Blender with the new
    regions written into the vertex groups, against the scaled columns; the groups are restored."""
    from kimono_addon.blender import scene_data
    from kimono_addon.core import fidelity

    case = next((c for c in cases if c[0] == "validation" and c[2]), None)
    if case is None:
        return None
    regions = [j.region for j in database.joints if j.name in fit["weights"]]
    old = scene_data.group_weights(scene.garment, regions)
    for joint in database.joints:
        if joint.name in fit["weights"]:
            scene_data.set_group_weights(scene.garment, joint.region, fit["weights"][joint.name])
    scene.pose(case[2])
    rotations = joint_rotations(database, case[2])
    r = way_ratios(databases, "paper", rotations)
    direct = scene.evaluated({t.name: float(v) for t, v in zip(database.targets, r)})
    base, cols = stored[("validation", case[1])][:2]
    predicted = fidelity.blend(base, cols * region_scales["paper_regions"][:, :, None], r)
    for i, region in enumerate(regions):
        scene_data.set_group_weights(scene.garment, region, old[:, i])
    return float(np.max(np.linalg.norm(direct - predicted, axis=1)) * 1000.0)


def markdown_table(result):
    lines = ["| way | validation sleeves mean / p95 / max | validation garment mean / p95 / max "
             "| real poses sleeves mean / p95 / max | real poses garment mean / p95 / max "
             "| leave-one-out sleeves mean / p95 / max | leave-one-out garment mean / p95 / max |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for way in WAYS + FITTED + WHAT_IFS + tuple(REGION_WAYS) + ("paper_swing_twist_cv", "own"):
        cells = []
        for s in ("validation", "real", "leave_one_out"):
            for part in ("sleeves", "garment"):
                st = result["summary"][s].get(way, {}).get(part)
                cells.append(f"{st['mean']:.1f} / {st['p95']:.1f} / {st['max']:.1f}" if st else "–")
        lines.append(f"| {way} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_heatmap(path, basis, heat, pose_name, sleeves):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ways = [w for w in WAYS + FITTED + WHAT_IFS + tuple(REGION_WAYS) if w in heat]
    top = max(float(np.percentile(heat[w], 99)) for w in ways) * 1000.0
    rows = 2 if len(ways) <= 10 else 3  # panels about as wide as tall
    columns = -(-len(ways) // rows)
    fig, axes = plt.subplots(rows, columns, figsize=(2.6 * columns, 2.9 * rows), dpi=90, squeeze=False)
    axes = axes.ravel()
    for ax in axes[len(ways):]:
        ax.axis("off")
    order = np.argsort(basis[:, 1])[::-1]  # draw back to front (front is -Y)
    for ax, way in zip(axes, ways):
        e = heat[way] * 1000.0
        im = ax.scatter(basis[order, 0], basis[order, 2], c=e[order], s=0.4, cmap="inferno", vmin=0, vmax=top,
                        linewidths=0, rasterized=True)
        ax.set_title(f"{way}\nsleeves mean {np.mean(e[sleeves]):.1f} mm", fontsize=8)
        ax.set_aspect("equal")
        ax.axis("off")
    fig.colorbar(im, ax=list(axes), shrink=0.6, label="vertex error (mm)")
    fig.suptitle(f"Error against the cloth simulation at {pose_name}\n(drawn on the rest garment, front view)",
                 fontsize=9)
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    from kimono_addon.blender.process import exit_process

    exit_process(main())
