"""Simulate Examples headless: every requested pose of one joint simulated, the garment saved
after each example, so a long run can be stopped (Ctrl-C) and run again to go on."""
import sys
import time

import bpy

from ...core import example_poses
from .. import garment as garment_model
from .. import interrupts
from ..examples import capture, part, poses, simulate
from .errors import PipelineError
from .scene import save_blend

MARGIN = part.MARGIN  # the CLI's default


def garment_with_joints(name=None):
    """The garment to make examples for: ``name``, or the scene's only mesh with kimono joints."""
    found = garment_model.in_scene(bpy.context.scene, with_targets=False)
    if name:
        found = [o for o in found if o.name == name]
        if not found:
            raise PipelineError(f"no garment named {name!r} with kimono joints in the scene")
    if len(found) != 1:
        names = ", ".join(o.name for o in found) or "none"
        raise PipelineError(f"choose the garment with --garment (garments with joints: {names})")
    return found[0]


def simulate_examples(garment, joint, pose_request, body_name, pins=(), quality="draft", redo=False, out=None,
                      from_nearest=False, margin=part.MARGIN):
    """Simulate the examples ``pose_request`` (keyword arguments of ``poses.requested``) asks
    for; after each, save the file to ``out``. The names made. Ctrl-C (``interrupts.Interrupted``)
    stops within a frame after putting the scene back, keeping (and having saved) the examples
    made so far, so a rerun on ``out`` goes on. ``margin``: the cloth is the joint's region and
    this many metres around it (None: the whole garment)."""
    try:
        rotations, repeated = example_poses.distinct(poses.requested(garment, joint, **pose_request))
        body = bpy.data.objects.get(body_name) if body_name else None
        simulate.check_inputs(garment, joint, body, list(pins))
        plan = poses.planned(garment, joint, rotations, redo)
    except capture.ExampleFailure as error:
        raise PipelineError(str(error)) from None
    if repeated:
        print(f"warning: {repeated} of the {len(rotations) + repeated} poses asked for repeat another within "
              f"{example_poses.REPEAT_DEG:g}° (the joint hardly moves there): each pose is simulated once", file=sys.stderr)
    skipped = len(rotations) - len(plan)
    if skipped:
        print(f"{skipped} of {len(rotations)} poses have an example already (--redo simulates them again)", file=sys.stderr)
    made, started = [], time.perf_counter()
    with interrupts.watch():
        for index, (name, rotation) in enumerate(plan):
            def progress(frame, frames, index=index, name=name):
                elapsed = time.perf_counter() - started
                share = (index + frame / frames) / len(plan)
                print(f"simulate {name} ({index + 1}/{len(plan)}) frame {frame}/{frames}  {elapsed:6.1f} s  "
                      f"ETA {elapsed / share * (1 - share):6.1f} s", file=sys.stderr, flush=True)
            one = time.perf_counter()
            try:
                # Ctrl-C: ``simulate.run`` stops after a frame, the scene put back and this example not made.
                simulate.simulate_example(garment, joint, rotation, body, list(pins), quality, name, progress,
                                          from_nearest, margin)
            except capture.ExampleFailure as error:
                raise PipelineError(str(error)) from None
            made.append(name)
            print(f"example {name}: {time.perf_counter() - one:.1f} s", file=sys.stderr)
            if out:
                save(out)
            interrupts.check()  # pressed during the save: this example is kept, the next not begun
    return made


def save(path):
    """Save the open file to ``path`` whole (``scene.save_blend``)."""
    save_blend(path)
