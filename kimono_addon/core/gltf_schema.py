"""The example database as glTF ``extras``: what an engine needs to drive a garment's morph
targets live from its own skeleton, beside the morph weights Blender sampled. Pure Python.

Written on the garment's node as ``extras.kimono_database``::

    {"schema": "kimono-database", "version": 1,
     "mode": "paper" | "smooth" | "fitted", "fallback": "nearest" | "rest",
     "rotation_order": "wxyz",
     "joints": [{"name": "ShoulderLeft", "bone": "LeftArm", "threshold": 0.024, "power": 2.0,
                 "distance": "rotation" | "swing_twist", "twist_weight": 0.25}, ...],
     "targets": [{"name": "ShoulderLeft_39", "joint": "ShoulderLeft", "morph": 2,
                  "rotation": [w, x, y, z]}, ...]}

``bone`` is the name of the joint bone's glTF node. A joint's pose is that node's rotation
relative to its rest rotation, ``q = rest^-1 * rotation``: Blender's exporter keeps each
non-root bone's own axes (the bone along +Y), so ``q`` is the pose bone's rotation Blender
read, and the examples' rotations compare with it as they are. ``morph`` is the target's index
among the mesh's morph targets (``mesh.extras.targetNames``).
"""
SCHEMA, VERSION = "kimono-database", 1


def database_extras(database, morph_index):
    """The ``extras.kimono_database`` object of ``database`` (a ``core.database.Database``);
    ``morph_index`` maps target name to its morph target index."""
    missing = [t.name for t in database.targets if t.name not in morph_index]
    if missing:
        raise ValueError(f"targets without a morph target: {', '.join(missing)}")
    return {
        "schema": SCHEMA, "version": VERSION, "mode": database.mode, "fallback": database.fallback,
        "rotation_order": "wxyz",
        "joints": [{"name": j.name, "bone": j.bone, "threshold": float(j.threshold), "power": float(j.power),
                    "distance": j.distance, "twist_weight": float(j.twist_weight)} for j in database.joints],
        "targets": [{"name": t.name, "joint": t.joint, "morph": int(morph_index[t.name]),
                     "rotation": [float(v) for v in database.examples[i]]} for i, t in enumerate(database.targets)],
    }


def read_database_extras(extras):
    """A ``core.database.Database`` from an ``extras.kimono_database`` object (and each target's
    morph index, in database order): the reference the JavaScript runtime is tested against."""
    from .database import Database, Joint, Target

    if not isinstance(extras, dict) or extras.get("schema") != SCHEMA:
        raise ValueError("not a kimono-database extras object")
    if extras.get("version") != VERSION:
        raise ValueError(f"kimono-database version {extras.get('version')!r} is not {VERSION}")
    joints = [Joint(j["name"], j["bone"], float(j["threshold"]), "", float(j.get("power", 2.0)),
                    j.get("distance", "rotation"), float(j.get("twist_weight", 0.25))) for j in extras["joints"]]
    targets = [Target(t["name"], t["joint"], tuple(t["rotation"])) for t in extras["targets"]]
    return Database(joints, targets, extras["mode"], extras["fallback"]), [int(t["morph"]) for t in extras["targets"]]
