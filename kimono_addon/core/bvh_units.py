"""A BVH clip's units, found from its skeleton: BVH files carry no unit, and clips come in metres,
centimetres, millimetres, inches, feet, or the CMU database's 1/0.45 inch. A person is about as
tall in any of them once scaled right, so the unit is the one that makes the skeleton's rest
height closest to a person's. ``--bvh-scale`` overrides it. Pure Python.

The scale matters where the clip itself becomes the armature (``build --armature CLIP.bvh``):
the garment is fitted to it in metres. A clip that drives another armature gives it rotations
only, which do not depend on the scale; there it sizes the imported clip's own armature to the
scene's."""
import math
import re

# Units a BVH clip is written in, as metres per unit.
UNITS = {"metres": 1.0, "centimetres": 0.01, "millimetres": 0.001, "inches": 0.0254, "feet": 0.3048,
         "CMU units (1/0.45 inch)": 0.0254 / 0.45}
PERSON_HEIGHT = 1.7  # metres: what a unit is judged by, on a log scale (a child or a giant still picks right)
PLAUSIBLE = (0.5, 3.5)  # metres: a skeleton outside this with every unit is not a person's; say so


class BvhUnitsError(ValueError):
    """A skeleton whose height cannot be read: one line."""


def rest_height(text, source="<bvh>"):
    """The skeleton's rest-pose height in the file's units: the extent of its joints and end
    sites along the vertical (Y, or Z where the file stands on Z; X is lateral in both)."""
    head = re.split(r"^\s*MOTION\b", text, maxsplit=1, flags=re.IGNORECASE | re.MULTILINE)[0]
    stack, points, position = [], [(0.0, 0.0, 0.0)], (0.0, 0.0, 0.0)
    pending = False  # an OFFSET is awaited for the joint just opened
    for line in head.splitlines():
        words = line.split()
        if not words:
            continue
        keyword = words[0].upper()
        if keyword == "{":
            stack.append(position)
            pending = True
        elif keyword == "}":
            if not stack:
                raise BvhUnitsError(f"{source}: its HIERARCHY closes more braces than it opens")
            position = stack.pop()
        elif keyword == "OFFSET" and pending:
            try:
                offset = [float(v) for v in words[1:4]]
            except ValueError:
                raise BvhUnitsError(f"{source}: an OFFSET that is not three numbers: {line.strip()[:60]!r}") from None
            if len(offset) != 3 or not all(math.isfinite(v) for v in offset):
                raise BvhUnitsError(f"{source}: an OFFSET that is not three numbers: {line.strip()[:60]!r}")
            parent = stack[-1] if stack else (0.0, 0.0, 0.0)
            position = tuple(p + o for p, o in zip(parent, offset))
            points.append(position)
            pending = False
    if len(points) < 3:
        raise BvhUnitsError(f"{source}: its HIERARCHY has too few joints to tell its size")
    extents = [max(p[axis] for p in points) - min(p[axis] for p in points) for axis in range(3)]
    return max(extents[1], extents[2])


def unit_of(height):
    """``(name, metres per unit, message)`` for a skeleton ``height`` units tall; ``message`` is
    empty unless no unit makes it a person's height."""
    if not (height > 0 and math.isfinite(height)):
        raise BvhUnitsError(f"a skeleton {height!r} units tall has no size to tell its unit by")
    name = min(UNITS, key=lambda n: abs(math.log(height * UNITS[n] / PERSON_HEIGHT)))
    metres = height * UNITS[name]
    message = ""
    if not PLAUSIBLE[0] <= metres <= PLAUSIBLE[1]:
        message = (f"the skeleton is {height:.4g} units tall, which no common unit makes a person's height "
                   f"(in {name}: {metres:.2f} m); pass --bvh-scale to set it")
    return name, UNITS[name], message
