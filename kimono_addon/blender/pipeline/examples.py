"""Making and editing a garment's examples, as steps: what the tab's example operators and the
command line's ``simulate`` and ``export-database`` call. Simulate Examples runs one frame at a
time (``ExampleRun``): the tab's modal operator steps it from a timer, the command line to the
end (``simulate_examples``, saving the garment after each example, so a long run can be stopped
with Ctrl-C and run again to go on)."""
import sys
import time
from typing import NamedTuple

import bpy

from ...core import example_poses
from .. import garment as garment_model
from .. import interrupts
from ..examples import capture, editing, export, joints, part, poses, simulate, suggest
from .errors import PipelineError, Progress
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


class ExamplePlan(NamedTuple):
    """What Simulate Examples is to make: ``examples`` (name, rotation) in order, for ``joint``
    against ``body`` with ``pins``; of the poses asked for, ``repeated`` repeat another and
    ``skipped`` have an example already."""
    joint: str
    body: object
    pins: list
    examples: list
    repeated: int
    skipped: int


def plan_examples(garment, joint, pose_request, body_name, pins=(), redo=False, example=""):
    """The examples the poses ``pose_request`` (keyword arguments of ``poses.requested``) ask
    for, checked before anything changes; with ``example``, that one example again at its own
    rotation (its joint's, whatever ``joint`` says)."""
    pins = list(pins)
    body = bpy.data.objects.get(body_name) if body_name else None
    if example:  # Re-simulate: the one example, at its own rotation, made again
        target = editing.example(garment, example)
        simulate.check_inputs(garment, target.joint, body, pins)
        return ExamplePlan(target.joint, body, pins, [(target.name, tuple(target.rotation))], 0, 0)
    rotations, repeated = example_poses.distinct(poses.requested(garment, joint, **pose_request))
    simulate.check_inputs(garment, joint, body, pins)
    planned = poses.planned(garment, joint, rotations, redo)
    return ExamplePlan(joint, body, pins, planned, repeated, len(rotations) - len(planned))


class ExampleRun:
    """Simulate Examples one Blender frame at a time: each of the plan's examples in turn, made
    and added when its simulation ends. ``step`` runs one frame; ``close`` stops (the scene put
    back as it was, the example under way not made). ``progress``: a ``Progress`` told of every
    frame, with the time left over the whole plan. ``close=True`` (the argument, not the method):
    the body's close contact (``simulate.settling``), for poses with an arm hanging by the torso."""

    def __init__(self, garment, plan, quality="draft", from_nearest=False, margin=part.MARGIN, progress=None,
                 close=False):
        self.garment, self.plan, self.quality = garment, plan, quality
        self.from_nearest, self.margin, self.progress = from_nearest, margin, progress
        self.close_contact = close  # not ``close``: that is the method that stops the run
        self.left = list(plan.examples)
        self.total = len(self.left)
        self.made = []
        self.seconds = 0.0  # the last example's
        self._steps = None

    def step(self):
        """One frame of the example under way (begun if none is); that example's name when this
        step made it, else None. Raises ``ExampleFailure`` (the example not made)."""
        name, rotation = self.left[0]
        if self._steps is None:
            self._began = time.perf_counter()
            self._steps = simulate.making_example(self.garment, self.plan.joint, rotation, self.plan.body,
                                                  self.plan.pins, self.quality, name, self.from_nearest, self.margin,
                                                  close=self.close_contact)
        try:
            frame, frames = next(self._steps)
        except StopIteration:
            self._steps = None
            self.left.pop(0)
            self.made.append(name)
            self.seconds = time.perf_counter() - self._began
            if self.progress is not None:
                self.progress.end()  # it may have settled before its last frame
            return name
        except BaseException:
            self._steps = None  # a generator that raised is finished
            raise
        if self.progress is not None:
            index = len(self.made)
            self.progress(frame, frames, label=f"simulate {name} ({index + 1}/{self.total}) frame",
                          share=(index + frame / frames) / self.total)
        return None

    def close(self):
        """Stop: the example under way is dropped and the scene put back as it was."""
        if self._steps is not None:
            self._steps.close()
            self._steps = None
        if self.progress is not None:
            self.progress.end()


def simulate_examples(garment, joint, pose_request, body_name, pins=(), quality="draft", redo=False, out=None,
                      from_nearest=False, margin=part.MARGIN, close=False):
    """Simulate the examples ``pose_request`` (keyword arguments of ``poses.requested``) asks
    for; after each, save the file to ``out``. The names made. Ctrl-C (``interrupts.Interrupted``)
    stops within a frame after putting the scene back, keeping (and having saved) the examples
    made so far, so a rerun on ``out`` goes on. ``margin``: the cloth is the joint's region and
    this many metres around it (None: the whole garment). ``close``: the body's close contact
    (``ExampleRun``)."""
    plan = plan_examples(garment, joint, pose_request, body_name, pins, redo)
    asked = len(plan.examples) + plan.skipped
    if plan.repeated:
        print(f"warning: {plan.repeated} of the {asked + plan.repeated} poses asked for repeat another within "
              f"{example_poses.REPEAT_DEG:g}° (the joint hardly moves there): each pose is simulated once", file=sys.stderr)
    if plan.skipped:
        print(f"{plan.skipped} of {asked} poses have an example already (--redo simulates them again)", file=sys.stderr)
    run = ExampleRun(garment, plan, quality, from_nearest, margin, Progress("simulate", len(plan.examples)), close)
    with interrupts.watch():
        try:
            while run.left:
                # Ctrl-C: noticed after a frame, the scene put back (``close``) and this example not made.
                name = run.step()
                if name is None:
                    interrupts.check()
                    continue
                print(f"example {name}: {run.seconds:.1f} s", file=sys.stderr)
                if out:
                    save(out)
                interrupts.check()  # pressed during the save: this example is kept, the next not begun
        finally:
            run.close()
    return run.made


def simulate_all(garment, plan, quality="draft", from_nearest=False, margin=part.MARGIN, close=False):
    """Every example of ``plan`` (``plan_examples``) simulated in one go, without progress; the names made.
    ``close``: the body's close contact (``ExampleRun``)."""
    run = ExampleRun(garment, plan, quality, from_nearest, margin, close=close)
    try:
        while run.left:
            run.step()
            interrupts.check()
    finally:
        run.close()
    return run.made


def add_example_at_pose(garment, joint_name, source="EVALUATED", shape_object="", shape_key="", name=""):
    """Keep a shape of the garment (``capture.posed_shape``'s ``source``) as the joint's example
    at the armature's current pose, called ``name`` (empty: proposed from the pose). Its name."""
    joint = capture.joint_of(garment, joint_name)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    rotation = capture.current_rotation(garment, joint, depsgraph)
    name = name or capture.proposed_name(garment, joint.name, rotation)
    capture.check_name(name)
    rest = capture.posed_shape(garment, joint, rotation, depsgraph, name, source, shape_object, shape_key)
    capture.add_example(garment, joint.name, rotation, rest, name, source=f"captured:{source.lower()}")
    return name


def add_joint(garment, name, bone, threshold):
    """A joint ``name`` driven by ``bone`` (``joints.add_joint``)."""
    return joints.add_joint(garment, name, bone, threshold)


def remove_example(garment, name):
    editing.remove_example(garment, name)


def rename_example(garment, name, new_name):
    editing.rename_example(garment, name, new_name)


def set_example_rotation(garment, name):
    """The example ``name`` stands for its joint's current pose from now on; the joint's name."""
    target = editing.example(garment, name)
    joint = capture.joint_of(garment, target.joint)
    editing.set_rotation(garment, name, capture.current_rotation(garment, joint, bpy.context.evaluated_depsgraph_get()))
    return joint.name


def suggest_next_poses(garment, joint, frames, count=3, separation=15.0):
    """``suggest.suggestions``: [(frame, degrees, rotation)], weakest first."""
    return suggest.suggestions(garment, joint, frames, count, separation)


def export_database(garment, folder, space="posed", overwrite=False):
    """Write ``garment``'s joints and examples as a delivery to ``folder`` (``export``); the manifest's path."""
    return export.export_database(garment, folder, space, overwrite)


def save(path):
    """Save the open file to ``path`` whole (``scene.save_blend``)."""
    save_blend(path)
