"""How the handler backend's ratios reach the key values: one plain driver per target key.

Setting key values from Python tags the Key, and Blender then copies the whole Key (every key
block's coordinates) to its evaluated copy before the garment is evaluated: most of what a
frame cost over baked F-curves (``make bench``'s "tagged write" way). Instead the handler
writes the ratios into one array property on the garment object (``kimono_ratios``) and tags
the object's transform, which copies the object alone; on each target key value a driver, the
simple expression ``r`` of the array's element, brings the ratio to the Key. Blender writes
the drivers' results into the evaluated Key and back into the original one, so the panel, a
bake and a saved file see them. Opened without the add-on, the keys keep the last ratios.
"""
from bpy.utils import escape_identifier

from .. import scene_data

PROPERTY = "kimono_ratios"




def _value_path(name):
    return f'key_blocks["{escape_identifier(name)}"].value'


def _element(index):
    return f'["{PROPERTY}"][{index}]'


def _reads(fcurve, garment):
    """The element of our array this driver reads, or None when it is not one of ours."""
    driver = fcurve.driver
    if driver.expression != "r" or len(driver.variables) != 1:
        return None
    target = driver.variables[0].targets[0]
    path = target.data_path
    if target.id != garment or not path.startswith(f'["{PROPERTY}"]['):
        return None
    return path


def ensure(garment, names):
    """Give the target keys ``names`` (database order) their drivers, unless they have them.

    Returns None when ready, or a message when a key value is driven by something else (it
    is then left alone, and the handler writes the key values itself)."""
    key = garment.data.shape_keys
    data = key.animation_data
    existing = {} if data is None else {f.data_path: f for f in data.drivers}
    ready = True
    for index, name in enumerate(names):
        fcurve = existing.get(_value_path(name))
        if fcurve is None:
            ready = False
            continue
        reads = _reads(fcurve, garment)
        if reads is None:
            return f"shape key {name!r} already has a driver: its value is written from Python instead"
        ready = ready and reads == _element(index) and not fcurve.mute and fcurve.driver.is_valid
    values = garment.get(PROPERTY)
    if ready and values is not None and len(values) == len(names):
        return None
    remove(garment)
    garment[PROPERTY] = [float(key.key_blocks[name].value) for name in names]  # no jump when it starts
    for index, name in enumerate(names):
        driver = scene_data.plain_driver(key, _value_path(name)).driver
        driver.type = "SCRIPTED"
        driver.expression = "r"
        variable = driver.variables.new()
        variable.name = "r"
        variable.type = "SINGLE_PROP"
        variable.targets[0].id_type = "OBJECT"
        variable.targets[0].id = garment
        variable.targets[0].data_path = _element(index)
    return None


def write(garment, ratios):
    """Hand this frame's ratios (database order) to the drivers."""
    garment[PROPERTY] = ratios
    garment.update_tag(refresh={"OBJECT"})


def remove(garment):
    """Remove the drivers and the array (the keys keep their last values). Returns how many drivers."""
    key = garment.data.shape_keys if garment.type == "MESH" else None
    data = key.animation_data if key is not None else None
    removed = 0
    if data is not None:
        for fcurve in [f for f in data.drivers if _reads(f, garment) is not None]:
            data.drivers.remove(fcurve)
            removed += 1
        if data.action is None and not data.drivers and not data.nla_tracks:
            key.animation_data_clear()
    if PROPERTY in garment.keys():
        del garment[PROPERTY]
    if removed:
        key.update_tag()
    return removed
