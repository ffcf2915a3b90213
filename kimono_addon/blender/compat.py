"""Differences between the Blender versions the add-on supports (4.2 LTS to 5.3), in one place.

The rest of the add-on calls these instead of testing versions itself. Each one asks the API
for the feature (an attribute, an enum item) rather than comparing version numbers, so a build
between the tested ones, or a later one that keeps the newer API, takes the right branch.
"""


# --- geometry-nodes modifier inputs -------------------------------------------------------------
# Up to 5.1 a Geometry Nodes modifier keeps its inputs as ID properties keyed by the socket's
# identifier (``modifier["Socket_1"]``, with ``"Socket_1_use_attribute"`` and
# ``"Socket_1_attribute_name"`` beside a field input). 5.2 takes ID properties off modifiers: the
# inputs are RNA properties under ``modifier.properties.inputs.<identifier>``, each with a
# ``value`` and, for a field, a ``type`` (VALUE or ATTRIBUTE) and an ``attribute_name``.

def _input_struct(modifier, identifier):
    properties = getattr(modifier, "properties", None)
    inputs = getattr(properties, "inputs", None)
    return getattr(inputs, identifier) if inputs is not None else None


def modifier_input(modifier, identifier):
    """The value of a Geometry Nodes modifier's input (None when it holds none)."""
    struct = _input_struct(modifier, identifier)
    return struct.value if struct is not None else modifier.get(identifier)


def modifier_inputs(modifier):
    """Every input of a Geometry Nodes modifier with a value: {identifier: value}."""
    tree = modifier.node_group
    if tree is None:
        return {}
    identifiers = [item.identifier for item in tree.interface.items_tree
                   if item.item_type == "SOCKET" and item.in_out == "INPUT" and item.socket_type != "NodeSocketGeometry"]
    return {identifier: modifier_input(modifier, identifier) for identifier in identifiers}


def set_modifier_input(modifier, identifier, value):
    struct = _input_struct(modifier, identifier)
    if struct is not None:
        struct.value = value
    else:
        modifier[identifier] = value


def set_modifier_input_attribute(modifier, identifier, attribute_name):
    """A field input read from the named attribute (a vertex group's name, say) or, when
    ``attribute_name`` is empty, from the input's single value."""
    struct = _input_struct(modifier, identifier)
    if struct is not None:
        struct.type = "ATTRIBUTE" if attribute_name else "VALUE"
        struct.attribute_name = attribute_name
    else:
        modifier[identifier + "_use_attribute"] = bool(attribute_name)
        modifier[identifier + "_attribute_name"] = attribute_name


def modifier_input_attribute(modifier, identifier):
    """The attribute a field input reads, or "" when it takes its single value."""
    struct = _input_struct(modifier, identifier)
    if struct is not None:
        return struct.attribute_name if struct.type == "ATTRIBUTE" else ""
    return modifier.get(identifier + "_attribute_name", "") if modifier.get(identifier + "_use_attribute") else ""


# --- actions ------------------------------------------------------------------------------------

def action_fcurves(animation_data):
    """The F-curve collection of the active action for this user: the slot's channel bag on
    Blender 4.4+ (slotted actions), ``action.fcurves`` before. None when there is no action."""
    action = animation_data.action if animation_data is not None else None
    if action is None:
        return None
    slot = getattr(animation_data, "action_slot", None)
    if slot is not None and hasattr(action, "layers") and len(action.layers):
        for layer in action.layers:
            for strip in layer.strips:
                bag = strip.channelbag(slot)
                if bag is not None:
                    return bag.fcurves
        return None
    return getattr(action, "fcurves", None)


def action_and_slot(animation_data):
    """(action, slot) of an ID's animation (slot None before 4.4); (None, None) without one."""
    if animation_data is None:
        return None, None
    return animation_data.action, getattr(animation_data, "action_slot", None)


def set_action_and_slot(animation_data, action_and_slot):
    """Put back what ``action_and_slot`` returned (4.4+ picks a slot when an action is set; the
    saved one is set again where it still exists)."""
    if animation_data is None:
        return
    action, slot = action_and_slot
    animation_data.action = action
    if action is not None and slot is not None and hasattr(animation_data, "action_slot"):
        try:
            animation_data.action_slot = slot
        except (TypeError, RuntimeError, ReferenceError):
            pass


# --- rendering ----------------------------------------------------------------------------------

# EEVEE's identifier is BLENDER_EEVEE_NEXT in Blender 4.2-4.5 and BLENDER_EEVEE again from 5.0.
ENGINE_IDS = {"CYCLES": ("CYCLES",), "WORKBENCH": ("BLENDER_WORKBENCH",), "EEVEE": ("BLENDER_EEVEE_NEXT", "BLENDER_EEVEE")}


def set_engine(scene, name):
    """Set ``scene``'s render engine by its plain name (CYCLES, EEVEE, WORKBENCH); the identifier
    this Blender knows it by, or None when it has none of them."""
    for identifier in ENGINE_IDS[name]:
        try:
            scene.render.engine = identifier
            return identifier
        except TypeError:
            continue
    return None


def set_video_output(image_settings):
    """Make ``image_settings`` write a video: from 5.0 the kind of output is chosen first."""
    if hasattr(image_settings, "media_type"):
        image_settings.media_type = "VIDEO"
    image_settings.file_format = "FFMPEG"


def sequencer_strips(editor):
    """The sequence editor's top-level strips (``strips`` from 5.0, ``sequences`` before)."""
    return editor.strips if hasattr(editor, "strips") else editor.sequences
