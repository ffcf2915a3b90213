"""Headless Blender cloth simulation of the kimono on the (posed) body."""
import time

import numpy as np

# Stiff kimono silk: barely stretches (high tension/compression), strong body (high
# bending), fairly light.  Values are Blender cloth-panel units.
CLOTH = dict(
    quality=10,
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
COLLISION = dict(distance_min=0.006, collision_quality=3, impulse_clamp=0.0)
BODY_COLLISION = dict(thickness_outer=0.006, thickness_inner=0.02, damping=0.5,
                      cloth_friction=40.0, use_culling=True)

QUALITY = {
    # name: (cloth substeps, collision substeps)
    "final": (10, 3),
    "draft": (5, 2),
}


def ensure_collision(body):
    if not any(m.type == "COLLISION" for m in body.modifiers):
        body.modifiers.new("Collision", "COLLISION")
    c = body.collision
    for k, v in BODY_COLLISION.items():
        setattr(c, k, v)


def add_cloth(ob, pin_group="Pin", quality="final", frame_end=100):
    for m in list(ob.modifiers):
        if m.type == "CLOTH":
            ob.modifiers.remove(m)
    mod = ob.modifiers.new("Cloth", "CLOTH")
    s = mod.settings
    for k, v in CLOTH.items():
        setattr(s, k, v)
    q, cq = QUALITY[quality]
    s.quality = q
    s.vertex_group_mass = pin_group
    s.pin_stiffness = 1.0
    s.use_internal_springs = False
    s.use_pressure = False
    s.bending_model = "ANGULAR"
    c = mod.collision_settings
    for k, v in COLLISION.items():
        setattr(c, k, v)
    c.collision_quality = cq
    c.use_collision = True
    c.use_self_collision = False
    pc = mod.point_cache
    pc.frame_start = 1
    pc.frame_end = frame_end
    return mod


def evaluated_coords(bpy, ob):
    dg = bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(dg)
    me = ev.data
    co = np.empty(len(me.vertices) * 3)
    me.vertices.foreach_get("co", co)
    return co.reshape(-1, 3)


def run(bpy, ob, n_frames, log=None, every=10):
    """Step the scene from frame 1 to n_frames; returns (coords, residual, history)."""
    scene = bpy.context.scene
    scene.frame_start = 1
    scene.frame_end = n_frames
    t0 = time.time()
    prev = None
    hist = []
    p95 = 0.0
    scene.frame_set(1)
    prev = evaluated_coords(bpy, ob)
    for f in range(2, n_frames + 1):
        scene.frame_set(f)
        co = evaluated_coords(bpy, ob)
        dv = np.sqrt(((co - prev) ** 2).sum(1))
        disp = float(dv.max())
        p95 = float(np.percentile(dv, 95))
        hist.append(disp)
        prev = co
        if log and (f % every == 0 or f == n_frames):
            log(f"    frame {f:3d}/{n_frames}  max disp {disp * 1000:7.2f} mm  "
                f"{time.time() - t0:6.1f} s")
    run.last_p95 = p95
    return prev, (hist[-1] if hist else 0.0), hist
