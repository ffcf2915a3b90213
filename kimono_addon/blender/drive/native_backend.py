"""The ``drivers`` backend: the garment's database compiled into Blender drivers.

Every expression is a *simple expression* (``driver.is_simple_expression``), which Blender
evaluates natively: no Python runs per frame, no "Auto Run Python Scripts" prompt, the shape is
right on the frame it is set, and the .blend plays the same on a machine without the add-on.

Layout (all intermediate values are custom properties ``kimono_drv_*`` on the garment object):

- ``kimono_drv_c_J``: joint J's threshold (a plain value, read as variable ``c``);
- ``kimono_drv_d_K``: target K's pose difference ``D`` from the joint bone's quaternion channels;
- per joint ``n`` (similar count), ``s`` (their sum of ``D``, mode ``paper``), ``m`` (smallest
  ``D``: fallback ``nearest``, and mode ``smooth``), ``C`` (its reach ``max(c, 2 m)``), ``e``
  (exact matches), ``W`` (sum of Shepard weights) and ``f`` (fade to rest, fallback ``rest``)
  for mode ``smooth``, with per target ``w`` (its Shepard weight); sums too long for one
  expression (255 characters) are cut into partial sums ``..._pI`` and added up;
- on the garment's Key, a driver per target key value giving its ratio.

Values between drivers are single precision (Blender's driver values are floats); ratios agree
with the handler backend's to about 1e-7. Where single precision cannot tell two values apart
the backends may differ: a distance within one float step of its threshold, or (fallback
``nearest``) two distinct examples equally near after rounding, which then both get 1 where the
handler picks the first; exact duplicates of an example are handled as the handler does. Joint
bones with quaternion rotation and no constraint read the raw channels (exactly what the handler
reads); other bones read Blender's local-space quaternion of the evaluated bone.
"""
import bpy
from bpy.app.handlers import persistent
from bpy.utils import escape_identifier

from .. import garment as garment_model
from .. import scene_data
from ..garment import wants_drivers
from . import key_relay, pose_reading, runtime

PREFIX = "kimono_drv_"
MAX_EXPRESSION = 255  # Blender cuts driver expressions at 255 characters
_stale = set()  # keys (``garment.key``) of garments whose drivers must be rebuilt (settings changed)
_signatures = {}  # garment key -> how its joint bones were read when compiled


def _prop(name):
    return f'["{PREFIX}{name}"]'


class _Builder:
    def __init__(self, garment):
        self.garment = garment
        self.drivers = 0
        self.longest = 0

    def value(self, name, value=0.0):
        self.garment[PREFIX + name] = float(value)
        return name

    def driver(self, owner, path, expression, variables):
        """``variables``: (name, source) where source is a property name of ours or a callable
        setting up the variable."""
        if len(expression) > MAX_EXPRESSION:
            raise ValueError(f"driver expression of {len(expression)} characters: {expression[:60]}...")
        fcurve = scene_data.plain_driver(owner, path)
        driver = fcurve.driver
        driver.type = "SCRIPTED"
        for variable in list(driver.variables):
            driver.variables.remove(variable)
        for name, source in variables:
            variable = driver.variables.new()
            variable.name = name
            if callable(source):
                source(variable)
            else:
                variable.type = "SINGLE_PROP"
                variable.targets[0].id_type = "OBJECT"
                variable.targets[0].id = self.garment
                variable.targets[0].data_path = _prop(source)
        driver.expression = expression
        if not driver.is_simple_expression:
            raise ValueError(f"not a simple expression: {expression}")
        self.drivers += 1
        self.longest = max(self.longest, len(expression))
        return fcurve

    def computed(self, name, expression, variables):
        self.value(name)
        self.driver(self.garment, _prop(name), expression, variables)
        return name

    def reduce(self, name, terms, combine="+", shared=()):
        """A property holding ``terms`` combined (``+`` or ``min``); each term is (text with
        ``{v}`` for its variable, source); ``shared`` are variables every term may use. Cut
        into partial results when too long."""
        if len(terms) == 1 and terms[0][0] == "{v}":
            return terms[0][1]
        shared = list(shared)
        chunks, current = [], []
        for term in terms:
            trial = current + [term]
            if current and (len(self._join(trial, combine)) > MAX_EXPRESSION or len(trial) > 60):
                chunks.append(current)
                current = [term]
            else:
                current = trial
        chunks.append(current)
        if len(chunks) == 1:
            return self.computed(name, self._join(chunks[0], combine), self._variables(chunks[0]) + shared)
        parts = [self.computed(f"{name}_p{i}", self._join(chunk, combine), self._variables(chunk) + shared)
                 for i, chunk in enumerate(chunks)]
        return self.reduce(name, [("{v}", part) for part in parts], combine)

    @staticmethod
    def _join(terms, combine):
        texts = [text.format(v=f"v{i}") for i, (text, _) in enumerate(terms)]
        if combine == "min":
            return texts[0] if len(texts) == 1 else "min(" + ",".join(texts) + ")"
        return "+".join(texts)

    @staticmethod
    def _variables(terms):
        variables = []
        for i, (_, source) in enumerate(terms):
            variables.append((f"v{i}", source))
        return variables


def _number(value):
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def _channel_variables(armature, bone):
    """Variables w, x, y, z: the bone's local rotation as a quaternion."""
    pose_bone = armature.pose.bones.get(bone)
    raw = pose_bone is not None and pose_bone.rotation_mode == "QUATERNION" and not pose_reading.constrained(pose_bone)
    variables = []
    for index, name in enumerate("wxyz"):
        def setup(variable, index=index, name=name):
            if raw:
                variable.type = "SINGLE_PROP"
                variable.targets[0].id_type = "OBJECT"
                variable.targets[0].id = armature
                variable.targets[0].data_path = f'pose.bones["{escape_identifier(bone)}"].rotation_quaternion[{index}]'
            else:
                variable.type = "TRANSFORMS"
                target = variable.targets[0]
                target.id = armature
                target.bone_target = bone
                target.transform_type = f"ROT_{name.upper()}"
                target.rotation_mode = "QUATERNION"
                target.transform_space = "LOCAL_SPACE"
        variables.append((name, setup))
    return variables


def _linear(coefficients):
    """``w*a+x*b+y*c+z*d`` of the bone's channels, the zero terms left out."""
    terms = [f"{n}*{_number(c)}" for n, c in zip("wxyz", coefficients) if c != 0.0]
    return "+".join(terms).replace("+-", "-") or "0"


def _distance_expression(example):
    """``D = ||log(q^-1 e)||^2 = acos(|q.e| / |q|)^2`` for a unit example ``e``."""
    return f"pow(acos(min(abs({_linear(example)})/sqrt(w*w+x*x+y*y+z*z),1)),2)"


def _swing_twist_distance(build, k, example, twist_weight, channels):
    """``quaternion.swing_twist_distance`` of example ``k`` as drivers. A driver's value is kept
    in single precision, and the swing is the acos of a number near 1 at small angles: from the
    relative rotation's components, rounded to floats, it would be off by a third of a degree.
    So each driver hands on an angle's square or an angle: the paper's D ``h`` (the whole turn's
    half angle, squared; one expression), the twist's ``t = atan2(|r_y|, |r_w|)`` (a ratio: no need to normalise ``q``),
    and, since ``cos sqrt(h) = cos(swing / 2) cos t``, ``D = acos(cos sqrt(h) / cos t)^2 + weight * t^2``."""
    ew, ex, ey, ez = (float(v) for v in example)
    whole = build.computed(f"h_{k}", _distance_expression(example), channels)
    relative_w, relative_y = _linear((ew, ex, ey, ez)), _linear((-ey, -ez, ew, ex))
    twist = build.computed(f"t_{k}", f"atan2(abs({relative_y}),abs({relative_w}))", channels)
    return build.computed(f"d_{k}", f"pow(acos(min(cos(sqrt(h))/cos(t),1)),2)+{_number(twist_weight)}*t*t",
                          [("h", whole), ("t", twist)])


def compile_drivers(garment):
    """Replace the garment's drivers by ones computing its database. Returns a summary dict.

    Raises ValueError when the settings cannot be compiled (the garment is left without drivers).
    """
    remove(garment)
    key_relay.remove(garment)  # the handler backend's, should they still be there
    armature = garment_model.armature_of(garment)
    if armature is None or armature.type != "ARMATURE":
        raise ValueError("no armature is set: choose the armature that drives this garment")
    database = garment_model.database_of(garment)
    if database.mode == "fitted":
        raise ValueError("the Shape-Aware mode is not compiled into drivers: use the handler backend")
    missing = garment_model.missing_keys(garment, database)
    if missing:
        raise ValueError(garment_model.missing_keys_message(missing))
    key = garment.data.shape_keys
    build = _Builder(garment)
    examples = database.examples
    try:
        for j, joint in enumerate(database.joints):
            members = [k for k, t in enumerate(database.targets) if t.joint == joint.name]
            if not members:
                continue
            if armature.pose.bones.get(joint.bone) is None:
                raise ValueError(f"bone {joint.bone!r} of joint {joint.name} is not in armature {armature.name!r}")
            threshold = build.value(f"c_{j}", joint.threshold)
            channels = _channel_variables(armature, joint.bone)
            if joint.distance == "swing_twist":
                d = {k: _swing_twist_distance(build, k, examples[k], joint.twist_weight, channels) for k in members}
            else:
                d = {k: build.computed(f"d_{k}", _distance_expression(examples[k]), channels) for k in members}
            c = ("c", threshold)
            similar = {}
            if database.mode == "paper":
                similar["n"] = build.reduce(f"n_{j}", [("({v}<=c)", d[k]) for k in members], shared=[c])
                similar["s"] = build.reduce(f"s_{j}", [("{v}*({v}<=c)", d[k]) for k in members], shared=[c])
                if database.fallback == "nearest":
                    similar["m"] = build.reduce(f"m_{j}", [("{v}", d[k]) for k in members], combine="min")
            else:
                # ratios.smooth_ratios: everything within reach C = max(c, 2 D_min).
                similar["m"] = build.reduce(f"m_{j}", [("{v}", d[k]) for k in members], combine="min")
                reach = build.computed(f"C_{j}", "max(c,2*m)", [c, ("m", similar["m"])])
                similar["C"] = reach
                similar["n"] = build.reduce(f"n_{j}", [("({v}<=C)", d[k]) for k in members], shared=[("C", reach)])
                similar["e"] = build.reduce(f"e_{j}", [("({v}<=0)", d[k]) for k in members])
                w = {k: build.computed(f"w_{k}", "pow((C-d)/d,2) if d>0 and d<=C else 0", [("C", reach), ("d", d[k])])
                     for k in members}
                similar["W"] = build.reduce(f"W_{j}", [("{v}", w[k]) for k in members])
                if database.fallback == "rest":
                    similar["f"] = build.computed(f"f_{j}", "min(max(2-m/c,0),1)", [c, ("m", similar["m"])])
            for position, k in enumerate(members):
                target = database.targets[k]
                variables = [("d", d[k]), ("c", threshold)]
                if database.mode == "paper":
                    earlier_same = any(tuple(examples[i]) == tuple(examples[k]) for i in members[:position])
                    fallback = "d<=m" if database.fallback == "nearest" and not earlier_same else "0"
                    expression = f"({fallback}) if n==0 else 0 if d>c else 1 if n==1 else (s-d)/((n-1)*s) if s>0 else 1/n"
                    names = ("n", "s", "m") if fallback != "0" else ("n", "s")
                else:
                    expression = "0 if d>C else (d<=0)/e if e>0 else w/W if W>0 else 1/n"
                    if database.fallback == "rest":
                        expression = f"f*({expression})"
                    names = ("C", "n", "e", "W", "f") if database.fallback == "rest" else ("C", "n", "e", "W")
                    variables.append(("w", w[k]))
                variables += [(v, similar[v]) for v in names]
                path = f'key_blocks["{escape_identifier(target.name)}"].value'
                block = key.key_blocks[target.name]
                block.slider_min, block.slider_max = min(block.slider_min, 0.0), max(block.slider_max, 1.0)
                build.driver(key, path, expression, variables)
    except Exception:
        remove(garment)
        raise
    garment[PREFIX + "compiled"] = 1
    _signatures[garment_model.key(garment)] = _signature(garment)
    _stale.discard(garment_model.key(garment))
    garment.update_tag()
    key.update_tag()
    return {"drivers": build.drivers, "longest_expression": build.longest,
            "properties": sum(1 for name in garment.keys() if name.startswith(PREFIX))}


def _object_drivers(garment):
    data = garment.animation_data
    return [] if data is None else [f for f in data.drivers if f.data_path.startswith(f'["{PREFIX}')]


def _key_drivers(garment):
    key = garment.data.shape_keys if garment.type == "MESH" else None
    data = key.animation_data if key is not None else None
    if data is None:
        return key, []
    ours = []
    for fcurve in data.drivers:
        if any(t.id == garment and t.data_path.startswith(f'["{PREFIX}')
               for v in fcurve.driver.variables for t in v.targets):
            ours.append(fcurve)
    return key, ours


def remove(garment):
    """Remove every driver and property this backend made on the garment. Returns how many drivers."""
    removed = 0
    data = garment.animation_data
    for fcurve in _object_drivers(garment):
        data.drivers.remove(fcurve)
        removed += 1
    key, curves = _key_drivers(garment)
    for fcurve in curves:
        key.animation_data.drivers.remove(fcurve)
        removed += 1
    for name in [n for n in garment.keys() if n.startswith(PREFIX)]:
        del garment[name]
    if data is not None and data.action is None and not data.drivers and not data.nla_tracks:
        garment.animation_data_clear()
    if key is not None and key.animation_data is not None:
        kd = key.animation_data
        if kd.action is None and not kd.drivers and not kd.nla_tracks:
            key.animation_data_clear()
    if removed:
        garment.update_tag()
        if key is not None:
            key.update_tag()
    return removed


def _signature(garment):
    """What decides how the joint bones are read: each one's rotation mode and constraints."""
    armature = garment_model.armature_of(garment)
    if armature is None or armature.pose is None:
        return None
    out = []
    for joint in garment_model.joints_of(garment):
        pose_bone = armature.pose.bones.get(joint.bone)
        out.append(None if pose_bone is None else (joint.bone, pose_bone.rotation_mode, pose_reading.constrained(pose_bone)))
    return (armature.name, tuple(out))


def _check_signatures(scene):
    # A bone's rotation mode or constraints changed since the compile: read it the other way.
    for garment in scene.objects:
        if garment.type == "MESH" and is_compiled(garment):
            signature = _signature(garment)
            known = _signatures.setdefault(garment_model.key(garment), signature)
            if signature != known:
                _stale.add(garment_model.key(garment))


def is_compiled(garment):
    return PREFIX + "compiled" in garment.keys()


def refresh(garment):
    """Make the garment's drivers match its settings: compiled on the drivers backend while
    enabled, removed otherwise. Problems are shown in the panel."""
    if not isinstance(garment, bpy.types.Object) or garment.type != "MESH":
        return None
    _stale.discard(garment_model.key(garment))
    if not wants_drivers(garment):
        if is_compiled(garment) or _object_drivers(garment):
            remove(garment)
        return None
    try:
        return compile_drivers(garment)
    except ValueError as error:
        runtime.report(garment, f"drivers backend: {error}")
        return None


@garment_model.on_change
def _mark_stale(garment):
    """Settings changed: rebuild the drivers at the next depsgraph update or frame change."""
    if isinstance(garment, bpy.types.Object) and (
            garment_model.setting(garment, "backend") == "drivers" or is_compiled(garment)):
        _stale.add(garment_model.key(garment))


@garment_model.on_release
def _let_go(garment):
    if is_compiled(garment) or garment_model.setting(garment, "backend") == "drivers":
        remove(garment)


@persistent
def check_after_update(scene=None, depsgraph=None):
    """After an edit (not on frame changes): notice bones read another way, then rebuild."""
    if scene is not None and depsgraph is not None and depsgraph.id_type_updated("OBJECT"):
        _check_signatures(scene)
    refresh_stale()


@persistent
def refresh_stale(*_args):
    if not _stale:
        return
    stale = [o for o in bpy.data.objects if o.type == "MESH" and garment_model.key(o) in _stale]
    _stale.clear()  # those gone from the file with the rest
    for garment in stale:
        refresh(garment)
