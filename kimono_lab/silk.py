"""The add-on's silk and quality presets changed for one measurement, and put back after."""
from contextlib import contextmanager

from kimono_addon.blender.examples import cloth


@contextmanager
def changed(silk=None, quality=None, preset=None):
    """``cloth.CLOTH`` updated by ``silk`` (name -> value) and, when ``quality`` is given,
    ``cloth.QUALITY[quality]`` replaced by ``preset``, until the block ends, whatever happens."""
    saved_silk, saved_preset = dict(cloth.CLOTH), cloth.QUALITY.get(quality)
    cloth.CLOTH.update(silk or {})
    if quality is not None:
        cloth.QUALITY[quality] = preset
    try:
        yield
    finally:
        if quality is not None:
            cloth.QUALITY[quality] = saved_preset
        cloth.CLOTH.clear()
        cloth.CLOTH.update(saved_silk)
