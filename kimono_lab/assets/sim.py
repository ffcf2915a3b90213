"""Headless Blender cloth simulation of the kimono on the (posed) body."""
import time

import numpy as np

from kimono_addon.blender.examples import cloth

# The add-on's own cloth setup (Simulate Examples): the same silk, collision and presets.
QUALITY = cloth.QUALITY


def ensure_collision(body):
    cloth.ensure_collision(body)


def add_cloth(ob, pin_group="Pin", quality="final", frame_end=100):
    for m in list(ob.modifiers):
        if m.type == "CLOTH":
            ob.modifiers.remove(m)
    return cloth.add_cloth(ob, pin_group, quality, frame_end)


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
