"""Accuracy measurement on the sample kimono (kimono_lab.accuracy): the superposition it relies
on, and what the database without a 0-degree example does at the T-pose."""
import os

import bpy
import numpy as np
import pytest

from kimono_addon.blender import garment as garment_model
from kimono_addon.core import fidelity
from kimono_lab import accuracy, fits

KIMONO = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "assets", "kimono")


@pytest.fixture(scope="module")
def kimono_blend(tmp_path_factory):
    return accuracy.build_scene(str(tmp_path_factory.mktemp("fidelity")))


@pytest.fixture
def scene(kimono_blend):
    bpy.ops.wm.open_mainfile(filepath=kimono_blend)
    return accuracy.Scene()


def test_each_way_is_base_plus_key_columns_at_a_pose(scene):
    database = garment_model.database_of(scene.garment)
    bones = {"LeftArm": (0.9659, 0.0, 0.0, -0.2588), "LeftForeArm": (0.9659, 0.0, 0.2588, 0.0)}
    scene.pose(bones)
    base, cols = scene.columns(database)
    ratios = database.evaluate(accuracy.joint_rotations(database, bones)).ratios
    assert np.count_nonzero(ratios) >= 2
    direct = scene.evaluated({t.name: float(r) for t, r in zip(database.targets, ratios)})
    assert np.max(fidelity.vertex_errors(direct, fidelity.blend(base, cols, ratios))) < 1e-5  # metres


def test_at_the_t_pose_the_nearest_fallback_adds_the_13_and_20_degree_shapes(scene):
    database = garment_model.database_of(scene.garment)
    truth = accuracy.read_truth(os.path.join(KIMONO, "kimono_rest.obj.gz"))
    scene.pose({})
    base, cols = scene.columns(database)
    rest = accuracy.joint_rotations(database, {})
    paper = database.evaluate(rest).ratios
    assert sorted(t.name for t, r in zip(database.targets, paper) if r) == [
        "ElbowLeft_20", "ElbowRight_20", "ShoulderLeft_13", "ShoulderRight_13"]
    assert fidelity.error_stats(fidelity.vertex_errors(base, truth))["max"] < 0.1  # skinning: the rest drape
    assert fidelity.error_stats(fidelity.vertex_errors(fidelity.blend(base, cols, paper), truth))["mean"] > 2.0
    with_rest = fits.with_rest_examples(database).evaluate(rest).ratios[:len(paper)]
    assert not np.any(with_rest)


def test_leave_one_out_predicts_an_inner_target_better_than_skinning(scene):
    database = garment_model.database_of(scene.garment)
    names = [t.name for t in database.targets]
    k = names.index("ShoulderLeft_39")
    bones = {"LeftArm": tuple(database.targets[k].rotation)}
    scene.pose(bones)
    base, cols = scene.columns(database)
    truth = accuracy.read_truth(os.path.join(KIMONO, "targets", "ShoulderLeft_39.obj.gz"))
    itself = fidelity.vertex_errors(fidelity.blend(base, cols, np.eye(len(names))[k]), truth)
    _, _, weights = scene.rest_space(database)
    region = weights["ShoulderLeft"] > 0
    skinned = fidelity.vertex_errors(base, truth)
    assert itself[region].mean() < 0.5 * skinned[region].mean()
    # The key is scaled by its region (shared with the elbow's, summing to at most 1): even the
    # target's own key does not give back its shape, the floor of any ratios.
    assert itself.max() > 0.01
    r = fidelity.ratios_without(database, k, accuracy.joint_rotations(database, bones))
    assert r[k] == 0 and r[names.index("ShoulderLeft_26")] > 0 and r[names.index("ShoulderLeft_52")] > 0
    loo = fidelity.vertex_errors(fidelity.blend(base, cols, r), truth).mean()
    assert loo < 0.8 * fidelity.vertex_errors(base, truth).mean()


def test_signed_depths_are_negative_inside_a_closed_mesh(blank):
    from mathutils.bvhtree import BVHTree

    from kimono_lab import fidelity_motion

    bpy.ops.mesh.primitive_cube_add(size=2.0)  # from -1 to 1, normals outwards
    cube = bpy.context.object
    tree = BVHTree.FromObject(cube, bpy.context.evaluated_depsgraph_get())
    depths = fidelity_motion.signed_depths(tree, np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 1.25], [0.9, 0.0, 0.0]]))
    assert depths == pytest.approx([-0.5, 0.25, -0.1], abs=1e-6)


def test_signed_depths_follow_the_winding_number_where_body_parts_overlap(blank):
    # A hand pushed into a belly: two closed boxes overlapping, in one mesh, and a thin
    # 6 degree wedge like a fingertip. The side of the nearest triangle is wrong for some points
    # here; the ray count must agree with the exact winding number everywhere.
    from closed_meshes import box, joined, wedge

    from kimono_lab import fidelity_motion
    from kimono_lab.winding import winding_numbers

    v, t = joined(box((0.0, 0.0, 0.0), (1.0, 1.0, 1.0)), box((0.5, 0.15, 0.05), (1.0, 0.6, 0.8)),
                  wedge((1.2, 0.0, 0.0)))
    points = np.random.default_rng(3).uniform([-0.8, -0.8, -0.8], [1.6, 0.8, 0.8], (400, 3))
    depth = fidelity_motion.signed_depths(fidelity_motion.surface_tree(v, t), points)
    winding = winding_numbers(points, v, t)
    assert np.any(winding > 1.5) and np.any((winding > 0.5) & (winding < 1.5)) and np.any(winding < 0.5)
    assert np.array_equal(depth < 0, winding > 0.5)


def test_signed_depths_count_two_parts_a_hair_apart_as_two_crossings(blank):
    # Leaving one part and entering the next 40 microns on (two toes touching) are two
    # crossings, not one surface found twice: the point above both is outside.
    from closed_meshes import box, joined

    from kimono_lab import fidelity_motion
    from kimono_lab.winding import winding_numbers

    v, t = joined(box((0.0, 0.0, 1.01), (1.0, 1.0, 1.0)),  # 2 mm above the point: its nearest surface
                  box((0.0, 0.0, 0.25), (1.0, 1.0, 0.5)), box((0.0, 0.0, -0.25002), (1.0, 1.0, 0.49996)))
    points = np.array([[0.1, 0.05, 0.508], [0.1, 0.05, 0.2], [0.1, 0.05, -0.2]])
    depth = fidelity_motion.signed_depths(fidelity_motion.surface_tree(v, t), points)
    assert np.array_equal(depth < 0, winding_numbers(points, v, t) > 0.5)
    assert depth[0] > 0 and depth[1] < 0 and depth[2] < 0


def test_signed_depths_count_both_sides_of_a_fold_micrometres_thick(blank):
    # A part (x from 0.2 to 0.4) and, beyond its -x side, a fold of skin 3 micrometres thick.
    # The rays from a point inside go away from its nearest skin (the +x side), through the
    # fold: the point is inside only if they count both sides of it.
    from closed_meshes import box, joined

    from kimono_lab import fidelity_motion
    from kimono_lab.winding import winding_numbers

    v, t = joined(box((0.3, 0.0, 0.0), (0.2, 2.0, 2.0)), box((0.0999985, 0.0, 0.0), (0.000003, 2.0, 2.0)))
    points = np.array([[0.35, 0.0, 0.0], [0.6, 0.0, 0.0]])
    depth = fidelity_motion.signed_depths(fidelity_motion.surface_tree(v, t), points)
    assert np.array_equal(depth < 0, winding_numbers(points, v, t) > 0.5)
    assert depth[0] == pytest.approx(-0.05) and depth[1] > 0
