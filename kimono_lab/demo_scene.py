"""Scene steps of the sample-kimono demo, each run in its own Blender process by demo.py:

    python scripts/demo_scene.py animate SCENE.blend OUT.blend [--frames 48]
    python scripts/demo_scene.py cloth SCENE.blend OUT.blend
    python scripts/demo_scene.py stage SCENE.blend OUT.blend

``animate`` gives the armature the T-pose -> A-pose motion (both shoulders down to the
database's lowest example, elbows bending a little), ``cloth`` swaps the shape keys for
Blender's cloth simulation of the same garment (the method's comparison), ``stage`` adds the
demo's camera and lights.
"""
import argparse
import math
import os
import sys

import bpy
from mathutils import Quaternion, Vector

from kimono_addon.blender.examples import cloth as silk  # this module's ``cloth`` is the demo step
from kimono_addon.blender.pipeline import render, scene
from kimono_addon.blender.process import exit_process

SHOULDER_DOWN_DEG = 65.0
ELBOW_BEND_DEG = 25.0


def _garment():
    found = [o for o in bpy.context.scene.objects if o.type == "MESH" and len(o.kimono.targets)]
    if not found:
        sys.exit("demo_scene: the scene has no driven garment")
    return found[0]


def local_rotation(armature, bone, world_axis, degrees):
    """Local rotation of a bone (its parent at rest) turning it about a world axis."""
    rest = armature.data.bones[bone].matrix_local.to_quaternion()
    q = rest.inverted() @ Quaternion(Vector(world_axis), math.radians(degrees)) @ rest
    return q.normalized()


def animate(frames):
    garment = _garment()
    rig = garment.kimono.armature
    scene = bpy.context.scene
    scene.render.fps = 24
    scene.frame_start, scene.frame_end = 1, frames
    rig.animation_data_create()
    rig.animation_data.action = None
    hold = max(1, frames // 8)  # a moment of T-pose, then the arms come down with ease-in/out
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        arm, fore = rig.pose.bones[f"{side}Arm"], rig.pose.bones[f"{side}ForeArm"]
        arm.rotation_mode = fore.rotation_mode = "QUATERNION"
        for frame, share in ((1, 0.0), (hold, 0.0), (frames - hold, 1.0), (frames, 1.0)):
            arm.rotation_quaternion = local_rotation(rig, arm.name, (0.0, sign, 0.0), SHOULDER_DOWN_DEG * share)
            fore.rotation_quaternion = local_rotation(rig, fore.name, (0.0, 0.0, -sign), ELBOW_BEND_DEG * share)
            arm.keyframe_insert("rotation_quaternion", frame=frame)
            fore.keyframe_insert("rotation_quaternion", frame=frame)
    for pose_bone in rig.pose.bones:
        pose_bone.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)


def cloth(frames):
    """The same garment under Blender's cloth simulation: keys and body guard off, body as
    collider, the pinned collar and obi following the skinning."""
    garment = _garment()
    render.skinning_only([garment])
    body = bpy.data.objects.get("Body")
    if body is not None:
        silk.ensure_collision(body)
    pin = "Pin" if "Pin" in garment.vertex_groups else ""
    silk.add_cloth(garment, pin_group=pin, quality="draft", frame_end=bpy.context.scene.frame_end)


def stage():
    """A three-quarter front camera on the whole figure, a key light and a soft fill."""
    scene = bpy.context.scene
    garment = _garment()
    figure = [garment] + [o for o in scene.objects if o.name == "Body"]
    render.add_framing_camera(scene, figure, "DemoCamera", offset=(0.55, -1.45, 0.05))
    for name, kind, energy, rotation in (("Key", "SUN", 3.5, (50, 0, 35)), ("Fill", "SUN", 1.0, (70, 0, -120))):
        light = bpy.data.objects.new(name, bpy.data.lights.new(name, kind))
        light.data.energy = energy
        light.data.angle = math.radians(8)
        light.rotation_euler = [math.radians(a) for a in rotation]
        scene.collection.objects.link(light)
    render.set_world_color(scene, (0.05, 0.05, 0.055), "DemoWorld")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("step", choices=["animate", "cloth", "stage"])
    parser.add_argument("blend")
    parser.add_argument("out")
    parser.add_argument("--frames", type=int, default=48)
    args = parser.parse_args()
    scene.ensure_registered()
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
    if args.step == "animate":
        animate(args.frames)
    elif args.step == "cloth":
        cloth(args.frames)
    else:
        stage()
    bpy.context.preferences.filepaths.save_version = 0  # no SCENE.blend1 beside the demo's files
    bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.out))
    exit_process(0)


if __name__ == "__main__":
    main()
