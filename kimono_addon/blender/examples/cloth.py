"""Blender's cloth as the examples are made with: stiff silk, the body as collider, two quality
presets. The sample kimono's asset build uses these same settings."""
import numpy as np

# Stiff kimono silk: barely stretches (high tension/compression), strong body (high bending),
# fairly light. Values are Blender cloth-panel units.
CLOTH = dict(
    mass=0.12,
    air_damping=5.0,
    tension_stiffness=80.0,
    compression_stiffness=80.0,
    shear_stiffness=40.0,
    bending_stiffness=6.0,
    tension_damping=10.0,
    compression_damping=10.0,
    shear_damping=10.0,
    bending_damping=1.0,
)
BODY_COLLISION = dict(thickness_outer=0.006, thickness_inner=0.02, damping=0.5, cloth_friction=40.0, use_culling=True)
# The close contact: the body's outer thickness, its grip and the cloth's collision distance (m),
# for poses that leave only millimetres between two parts of the body. An arm hanging within
# about 20 degrees of straight down lies 1 to 5 mm from the torso, and the sleeve's inner layer
# and the body panel must pass between them: with the default 6 + 6 mm and a strong grip the
# cloth caught there has no room, bunches into a rope and tears at the armhole (the sample
# kimono's arm 5 degrees from hanging: 99.9% of edges below 1.73x; close: 1.08x). Thinner
# contact lets cloth nearer the body, so it is asked for, not the default.
CLOSE_CONTACT = dict(thickness_outer=0.001, cloth_friction=2.0, distance=0.001)  # 1 mm: the least Blender takes


class Quality:
    """What a preset sets: cloth and collision substeps, the collision distance, how many frames
    the bone takes to reach the pose, and how the settling ends (a residual test over the joint's
    region: after at least ``min_hold_frames``, 95% of its vertices move less than
    ``settle_mm`` a frame for ``settle_frames`` frames in a row; at most ``hold_frames``). The
    95th percentile, not the largest step: a few vertices of a hem brushing the body keep
    twitching by a millimetre or two long after the garment hangs; the region, not the whole
    garment: the pinned body of a kimono is still long before its sleeves are."""

    def __init__(self, substeps, collision_substeps, distance, move_frames, hold_frames, settle_mm, min_hold_frames,
                 settle_frames=3):
        self.substeps, self.collision_substeps, self.distance = substeps, collision_substeps, distance
        self.move_frames, self.hold_frames, self.min_hold_frames = move_frames, hold_frames, min_hold_frames
        self.settle_mm, self.settle_frames = settle_mm, settle_frames


QUALITY = {
    "final": Quality(substeps=10, collision_substeps=3, distance=0.006, move_frames=24, hold_frames=72, settle_mm=1.0,
                     min_hold_frames=12),
    "draft": Quality(substeps=5, collision_substeps=2, distance=0.006, move_frames=12, hold_frames=24, settle_mm=2.0,
                     min_hold_frames=6),
}


def ensure_collision(body, close=False):
    """``body`` collides with cloth (a Collision modifier, made if missing), with the
    ``CLOSE_CONTACT`` if ``close``. True when it was made."""
    made = not any(m.type == "COLLISION" for m in body.modifiers)
    if made:
        body.modifiers.new("Collision", "COLLISION")
    settings = dict(BODY_COLLISION)
    if close:
        settings.update(thickness_outer=CLOSE_CONTACT["thickness_outer"], cloth_friction=CLOSE_CONTACT["cloth_friction"])
    for name, value in settings.items():
        setattr(body.collision, name, value)
    return made


def add_cloth(obj, pin_group="", quality="final", frame_end=100, name="Cloth", close=False):
    """A Cloth modifier at the end of ``obj``'s stack with the silk settings and the preset's
    substeps, pinned by ``pin_group`` (empty: not pinned); its collision distance the
    ``CLOSE_CONTACT``'s if ``close``."""
    preset = QUALITY[quality]
    modifier = obj.modifiers.new(name, "CLOTH")
    settings = modifier.settings
    for key, value in CLOTH.items():
        setattr(settings, key, value)
    settings.quality = preset.substeps
    settings.vertex_group_mass = pin_group
    settings.pin_stiffness = 1.0
    settings.use_internal_springs = False
    settings.use_pressure = False
    settings.bending_model = "ANGULAR"
    collision = modifier.collision_settings
    collision.distance_min = CLOSE_CONTACT["distance"] if close else preset.distance
    collision.collision_quality = preset.collision_substeps
    collision.impulse_clamp = 0.0
    collision.use_collision = True
    collision.use_self_collision = False
    modifier.point_cache.frame_start = 1
    modifier.point_cache.frame_end = frame_end
    return modifier


def evaluated_positions(obj, depsgraph):
    """``obj``'s evaluated vertex positions (object space), (V, 3) float64."""
    mesh = obj.evaluated_get(depsgraph).data
    positions = np.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", positions)
    return positions.reshape(-1, 3)
