"""Settings owned by the garment object (``Object.kimono``), saved in the .blend with it."""
import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    PointerProperty,
    StringProperty,
)

from ..core.database import DEFAULT_TWIST_WEIGHT
from ..core.joints import DEFAULT_THRESHOLD
from . import garment as garment_model
from .drive import native_backend
from .guard import body_guard


def _changed(self, context):
    garment_model.changed(self.id_data)


def _backend_changed(self, context):
    garment_model.changed(self.id_data)
    native_backend.refresh(self.id_data)  # at once: the other backend takes over on this frame


def _is_armature(self, obj):
    return obj.type == "ARMATURE"


def _guard_way(index):
    """Get and set for which body guard is evaluated in the viewport (``index`` 0) or in renders
    (1): the state is the guard modifiers' own switches (also when switched in the stack)."""
    names = [item[0] for item in body_guard.WAY_ITEMS]

    def get(settings):
        return names.index(body_guard.ways(settings.id_data)[index])

    def set(settings, value):
        wanted = list(body_guard.ways(settings.id_data))
        wanted[index] = names[value]
        if body_guard.guard_modifiers(settings.id_data):
            body_guard.set_ways(settings.id_data, *wanted)

    return {"get": get, "set": set}


class KimonoJoint(bpy.types.PropertyGroup):
    # ``name`` (inherited) is the Kinect v2 joint name, e.g. ShoulderRight.
    bone: StringProperty(name="Bone", description="Armature bone that drives this joint", update=_changed)
    threshold: FloatProperty(
        name="Threshold",
        description="Largest pose difference ||log(q_in^-1 q_example)||^2 at which an example still counts as similar",
        default=DEFAULT_THRESHOLD, min=1e-6, soft_max=1.0, precision=4, step=0.1, update=_changed,
    )
    region: StringProperty(name="Region", description="Vertex group limiting this joint's targets", update=_changed)
    power: FloatProperty(
        name="Power", description="Shepard power of the Shape-Aware mode (2 is Smooth's); Auto Powers picks "
        "the one with the least leave-one-out error",
        default=2.0, min=0.05, soft_max=8.0, precision=2, update=_changed,
    )
    distance: EnumProperty(
        name="Distance", description="How the joint's pose is compared with its examples'",
        items=[("rotation", "Whole Rotation", "The paper's D: the whole turn between the pose and an example, its "
                "twist about the bone counted as much as where the bone points"),
               ("swing_twist", "Swing and Twist", "Where the bone points counts fully, its twist about itself by the "
                "Twist Weight: capture twists arms a lot that a sleeve barely shows")],
        default="rotation", update=_changed,
    )
    twist_weight: FloatProperty(
        name="Twist Weight", description="With Swing and Twist: how much the turn about the bone counts against "
        "where it points (1: about as in Whole Rotation, 0: not at all)",
        default=DEFAULT_TWIST_WEIGHT, min=0.0, max=100.0, soft_max=1.0, precision=3, update=_changed,
    )


class KimonoTarget(bpy.types.PropertyGroup):
    # ``name`` (inherited) is the shape key holding the target shape.
    joint: StringProperty(name="Joint", description="Driving joint of this example", update=_changed)
    rotation: FloatVectorProperty(
        name="Rotation", description="The joint bone's local rotation at this example (w, x, y, z)",
        size=4, subtype="QUATERNION", default=(1.0, 0.0, 0.0, 0.0), update=_changed,
    )
    space: EnumProperty(
        name="Authored in",
        items=[("posed", "Posed", "The shape was authored as the garment hangs in the pose"),
               ("rest", "Rest", "The shape was authored in the rest pose's space")],
        default="posed",
    )
    source: StringProperty(name="Source", description="Where the shape was imported from")


class KimonoSettings(bpy.types.PropertyGroup):
    enabled: BoolProperty(
        name="Drive Shapes", description="Set the target shape keys from the armature's pose on every frame",
        default=False, update=_changed,
    )
    armature: PointerProperty(
        name="Armature", type=bpy.types.Object, poll=_is_armature, update=_changed,
        description="Armature whose pose drives the garment",
    )
    mode: EnumProperty(
        name="Mode",
        items=[("paper", "Paper", "The published blend ratios (S - D_k) / sum (S - D_m) over the similar set"),
               ("smooth", "Smooth", "Normalised Shepard weights ((C - D)+ / (C D))^2: continuous, exact at each example"),
               ("fitted", "Shape-Aware", "Smooth with the rest pose as an example and each joint's fitted power: "
                "exact at rest and at each example (handler backend only)")],
        default="paper", update=_changed,
    )
    fallback: EnumProperty(
        name="No Similar Example",
        items=[("nearest", "Nearest", "The closest example gets the whole shape (Smooth: the nearest cross-fade)"),
               ("rest", "Rest", "All of the joint's targets go to 0 (Smooth: fading out between the threshold "
                "and twice it)")],
        default="nearest", update=_changed,
    )
    backend: EnumProperty(
        name="Backend",
        items=[("handler", "Handler", "Python frame handlers set the keys (works with any rig)"),
               ("drivers", "Drivers", "Native Blender drivers with simple expressions: no Python per frame, "
                                      "plays without the add-on")],
        default="handler", update=_backend_changed,
    )
    guard_viewport: EnumProperty(
        name="Guard in Viewport", items=body_guard.WAY_ITEMS, **_guard_way(0),
        description="The body guard evaluated in the viewport and in playback (Fast by default; Off plays as "
                    "fast as without a guard)",
    )
    guard_render: EnumProperty(name="Guard in Renders", items=body_guard.WAY_ITEMS, **_guard_way(1),
                               description="The body guard applied in renders (Exact by default)")
    joints: CollectionProperty(type=KimonoJoint)
    targets: CollectionProperty(type=KimonoTarget)


classes = (KimonoJoint, KimonoTarget, KimonoSettings)


def register_extra():
    bpy.types.Object.kimono = PointerProperty(type=KimonoSettings)


def unregister_extra():
    del bpy.types.Object.kimono
