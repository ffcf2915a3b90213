"""Simulate Examples: Blender's cloth takes the garment from its rest drape into a pose of one
joint, with the body as collider and the garment pinned where the user says (collar, obi...);
the settled shape becomes that joint's example at that pose (``capture``).

``simulation`` is a generator, one Blender frame a step, so the tab's operator can show
progress and stop between frames (Esc); headless runs step it to the end (``run``; Ctrl-C in a
command stops it between frames too). Whatever happens, the garment, the armature, the body and
the scene are left as they were: the driving and the body guard are switched off and every key
set to 0 for the simulation (the examples are made from the rest drape), the other bones are
at rest, and all of it is put back after.
"""
import math
from contextlib import ExitStack, closing, contextmanager

import bpy
import numpy as np

from ...core import coverage
from ...core import quaternion as qn
from .. import garment as garment_model
from .. import interrupts, posing, scene_data
from . import capture, cloth, part

PIN_GROUP = "KimonoSimulatePin"  # the named pin groups, combined, while a simulation runs
MAX_STEP = 0.25  # metres a vertex may move in one frame before the cloth counts as exploded
EASY_TURN = 70.0  # degrees a bone turns in the preset's move frames; larger turns take longer


def check_inputs(garment, joint_name, body, pins):
    """Everything a simulation needs, checked before anything changes. The joint's settings."""
    if garment is None or garment.type != "MESH":
        raise capture.ExampleFailure("select the garment: a mesh object")
    joint = capture.joint_of(garment, joint_name)
    if body is None:
        raise capture.ExampleFailure("choose the body mesh the cloth collides with")
    if body.type != "MESH":
        raise capture.ExampleFailure(f"the body {body.name!r} is not a mesh object")
    if body == garment:
        raise capture.ExampleFailure("the body must be another object than the garment")
    missing = [p for p in pins if p not in garment.vertex_groups]
    if missing:
        groups = ", ".join(g.name for g in garment.vertex_groups) or "none"
        raise capture.ExampleFailure(f"garment {garment.name!r} has no vertex group {missing[0]!r} to pin (its groups: {groups})")
    return joint


def nearest_example(garment, joint_name, rotation, exclude=()):
    """The joint's example nearest ``rotation`` by the bone's own turn between them, if it is
    nearer than the rest pose: (name, rotation), or None. Examples named in ``exclude`` are
    not considered (the one being made again, say)."""
    key = garment.data.shape_keys
    candidates = [(t.name, tuple(t.rotation)) for t in garment_model.targets_of(garment)
                  if t.joint == joint_name and key is not None and t.name in key.key_blocks and t.name not in exclude]
    if not candidates:
        return None
    degrees, index = coverage.nearest([rotation], [r for _, r in candidates], full=True)
    rest_degrees = coverage.angles_to_examples(rotation, qn.IDENTITY, full=True)[0, 0]
    return candidates[int(index[0])] if degrees[0] < rest_degrees - 1e-7 else None


def simulation(garment, joint_name, rotation, body, pins=(), quality="draft", name=None, start=None, pose=None,
               margin=part.MARGIN, close=False):
    """Step by step (yields ``(frame, frames)``), simulate ``garment`` into ``rotation`` of
    ``joint_name``'s bone and return, as the generator's value, the example's rest-space
    positions (V, 3). Raises ``ExampleFailure`` naming the example when the cloth explodes.

    ``start``: (name, rotation) of an example of the joint to start from instead of the rest
    drape (``nearest_example``): the cloth begins in that example's settled shape at its pose, so
    it travels less and the bone's move takes frames in proportion to the turn left.
    ``pose``: other bones' rotations (bone -> ``wxyz``) held with the joint's, as the manifest's
    ``pose`` of an example made with, say, the elbow bent. ``margin``: the cloth is the joint's
    region and this many metres of the garment around it (``part``); None: the whole garment.
    ``close``: the body's close contact (``settling``), for an arm hanging by the torso."""
    joint = check_inputs(garment, joint_name, body, pins)
    rotation = tuple(qn.as_unit(rotation))
    name = name or joint_name
    full = dict(pose or {})
    full[joint.bone] = rotation
    region = _region(garment, joint)
    posed = yield from settling(garment, garment_model.armature_of(garment), full, body, pins, quality, name,
                                start=start and (start[0], {joint.bone: start[1]}), region=region,
                                keep=part.keep_mask(garment, region, margin), close=close)
    return capture.to_rest(garment, full, posed, name)


def settling(garment, armature, pose, body, pins=(), quality="draft", name="shape", start=None, region=None,
             hold=None, stop_early=True, keep=None, close=False):
    """Step by step (yields ``(frame, frames)``), move ``armature``'s bones from rest into
    ``pose`` (bone -> ``wxyz``) with ``garment`` as cloth on ``body``, let it settle, and return
    its posed positions (V, 3), garment object space. What Simulate Examples and the sample's
    asset build both simulate with; nothing of the scene is changed after.

    ``start``: (shape key, {bone: rotation}): begin in that key's shape at those rotations.
    ``region``: the vertices (bool mask) whose settling ends the run; all by default. ``hold``:
    the most frames to hold the pose while it settles (the preset's by default), all of them
    unless ``stop_early`` (the residual test). ``keep``: the vertices (bool mask) the cloth is
    simulated on, cut out with their rim pinned (``part.cut``); the others come back skinned.
    ``close``: the body's ``cloth.CLOSE_CONTACT`` (an arm hanging by the torso). A
    freshly cut garment's rest drape (an empty
    ``pose``) is held longer and whole: it is the Basis every example is made from. The bones
    take the preset's move frames for a turn of up to ``EASY_TURN`` degrees, and longer in
    proportion beyond: a forearm swung far in a short time snags its sleeve on the hand."""
    preset = cloth.QUALITY[quality]
    pose = {bone: np.array(qn.as_unit(q)) for bone, q in pose.items()}
    missing = [b for b in pose if armature.pose.bones.get(b) is None]
    if missing:
        raise capture.ExampleFailure(f"{name!r}: armature {armature.name!r} has no bone {missing[0]!r}")
    origins = {bone: np.array(qn.as_unit((start[1] if start else {}).get(bone, qn.IDENTITY))) for bone in pose}
    turn = max((qn.angle(qn.multiply(qn.conjugate(origins[b]), q)) for b, q in pose.items()), default=0.0)
    full_turn = max((qn.angle(q) for q in pose.values()), default=0.0)
    # No pose (a rest drape): nothing to move, the hold alone.
    move = max(1.0, math.degrees(full_turn) / EASY_TURN) * (preset.move_frames if pose else 0)
    if start is not None:
        move *= min(1.0, turn / max(full_turn, 1e-9))
    move = max(2, int(math.ceil(move)))
    frames = 1 + move + (preset.hold_frames if hold is None else hold)
    if region is None or not np.any(region):
        region = np.ones(len(garment.data.vertices), dtype=bool)
    with _simulating(garment, armature, body, pins, quality, frames, keep, close) as (scene, sheet, indices):
        bones = {b: armature.pose.bones[b] for b in pose}
        if start is not None:
            # The cloth starts in the example's settled shape: its key stays at 1 throughout
            # (changing a key during the simulation would throw the cloth's cache away), and
            # the cloth's own lengths come from the Basis.
            sheet.data.shape_keys.key_blocks[start[0]].value = 1.0
        size = float(np.ptp(_positions(sheet), axis=0).max())
        region = region[indices]
        previous, calm = None, 0
        for frame in range(1, frames + 1):
            t = min(1.0, (frame - 1) / move)
            for b, bone in bones.items():
                bone.rotation_quaternion = _slerp(origins[b], pose[b], _ease(t))
            scene.frame_set(frame)
            positions = _positions(sheet)
            steps = np.zeros(1) if previous is None else np.sqrt(((positions - previous) ** 2).sum(1))
            step, typical = float(steps.max()), float(np.percentile(steps[region] if steps.size > 1 else steps, 95))
            if not np.all(np.isfinite(positions)) or step > MAX_STEP or np.ptp(positions, axis=0).max() > 3.0 * size:
                raise capture.ExampleFailure(f"example {name!r}: the cloth exploded at frame {frame} (a vertex moved "
                                             f"{step * 1000:.0f} mm in one frame); try quality 'final' or a pose "
                                             "closer to rest")
            previous = positions
            yield frame, frames
            if t >= 1.0 and stop_early:  # the pose is reached: settle until the region stops moving
                calm = calm + 1 if typical * 1000.0 < preset.settle_mm else 0
                if calm >= preset.settle_frames and frame - 1 - move >= preset.min_hold_frames:
                    break
        posed = previous
        if sheet is not garment:
            posed = _positions(garment)  # skinned: the driving, keys and other modifiers are off
            posed[indices] = previous
    return posed


def making_example(garment, joint_name, rotation, body, pins=(), quality="draft", name=None, from_nearest=False,
                   margin=part.MARGIN, close=False):
    """``simulation`` that adds the example when it ends: yields ``(frame, frames)``, returns the
    name. ``from_nearest``: start from the joint's nearest example, when one is nearer than rest.
    ``margin``, ``close``: as ``simulation``'s (margin None: the whole garment)."""
    name = name or capture.proposed_name(garment, joint_name, rotation)
    capture.check_name(name)
    # Redoing an example: start from another one, never from itself.
    start = nearest_example(garment, joint_name, rotation, exclude={name}) if from_nearest else None
    rest_positions = yield from simulation(garment, joint_name, rotation, body, pins, quality, name, start,
                                           margin=margin, close=close)
    capture.add_example(garment, joint_name, rotation, rest_positions, name, source=f"simulated:{quality}")
    return name


def run(steps, progress=None):
    """Step a simulation generator to its end, telling ``progress(frame, frames)``; its value.
    Ctrl-C in a command (``interrupts``) stops it after a frame."""
    # closing: stopped early (Ctrl-C, an error in ``progress``), the generator puts the scene back
    # now, not when the traceback holding it is freed.
    with closing(steps):
        while True:
            try:
                frame, frames = next(steps)
            except StopIteration as done:
                return done.value
            interrupts.check()
            if progress is not None:
                progress(frame, frames)


def _region(garment, joint):
    """The vertices whose settling ends a simulation: the joint's region (all when it has none)."""
    if joint.region and joint.region in garment.vertex_groups:
        inside = scene_data.group_weights(garment, [joint.region])[:, 0] > 0
        if inside.any():
            return inside
    return np.ones(len(garment.data.vertices), dtype=bool)


def _positions(obj):
    return cloth.evaluated_positions(obj, bpy.context.evaluated_depsgraph_get())


def _ease(t):
    return 0.5 - 0.5 * math.cos(math.pi * t)  # starts and stops gently: less for the cloth to overshoot


def _slerp(a, b, t):
    if float(np.dot(a, b)) < 0.0:
        b = -b
    omega = math.acos(max(-1.0, min(1.0, float(np.dot(a, b)))))
    if omega < 1e-9:
        return tuple(b)
    return tuple((math.sin((1 - t) * omega) * a + math.sin(t * omega) * b) / math.sin(omega))


@contextmanager
def _simulating(garment, armature, body, pins, quality, frames, keep=None, close=False):
    """The scene set up for one simulation, and put back as it was whatever happens. Yields the
    scene, the object the cloth is on (the garment, or the part ``keep`` of it: ``part.cut``) and
    the garment's index of each of that object's vertices."""
    scene = bpy.context.scene
    key = garment.data.shape_keys
    saved = {
        "frame": (scene.frame_current, scene.frame_start, scene.frame_end),
        "enabled": garment_model.setting(garment, "enabled"),
        "values": [b.value for b in key.key_blocks] if key is not None else [],
        "modifiers": [(m, m.show_viewport) for m in garment.modifiers],
    }
    made_collision = False
    # A collider the body had already keeps its own settings after (the simulation sets its own).
    collider = {name: getattr(body.collision, name) for name in cloth.BODY_COLLISION} if any(
        m.type == "COLLISION" for m in body.modifiers) else None
    try:
        with posing.rest_pose(armature):
            try:
                garment_model.configure(garment, enabled=False)
                if key is not None:
                    for block in key.key_blocks:
                        block.value = 0.0
                for m in garment.modifiers:
                    if m.type not in {"ARMATURE"}:
                        m.show_viewport = False  # the body guard and the like: the cloth collides instead
                weights = np.zeros(len(garment.data.vertices))
                if pins:
                    weights = np.max(scene_data.group_weights(garment, list(pins)), axis=1)
                with ExitStack() as stack:
                    sheet, indices = garment, np.arange(len(weights))
                    if keep is not None and not np.all(keep):
                        sheet, indices, weights = stack.enter_context(part.cut(garment, keep, weights))
                    pin = ""
                    if weights.any():
                        scene_data.set_group_weights(sheet, PIN_GROUP, weights)
                        pin = PIN_GROUP
                    made_collision = cloth.ensure_collision(body, close)
                    modifier = cloth.add_cloth(sheet, pin, quality, frame_end=frames, name="KimonoSimulateCloth",
                                               close=close)
                    if sheet is garment:
                        stack.callback(garment.modifiers.remove, modifier)  # the cut goes with its own
                    else:
                        part.match_springs(modifier.settings, garment, sheet)
                    if sheet.data.shape_keys is not None:
                        # the cloth's own lengths, whatever it starts from
                        modifier.settings.rest_shape_key = sheet.data.shape_keys.reference_key
                    scene.frame_start, scene.frame_end = 1, frames
                    yield scene, sheet, indices
            finally:
                if made_collision:
                    body.modifiers.remove(next(m for m in body.modifiers if m.type == "COLLISION"))
                elif collider is not None:
                    for name, value in collider.items():
                        setattr(body.collision, name, value)
                group = garment.vertex_groups.get(PIN_GROUP)
                if group is not None:
                    garment.vertex_groups.remove(group)
    finally:
        for m, shown in saved["modifiers"]:
            m.show_viewport = shown
        if key is not None:
            for block, value in zip(key.key_blocks, saved["values"]):
                block.value = value
        garment_model.configure(garment, enabled=saved["enabled"])
        current, start, end = saved["frame"]
        scene.frame_start, scene.frame_end = start, end
        scene.frame_set(current)
