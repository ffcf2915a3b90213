"""Export glTF: the driven garment outside Blender. Blender's own glTF exporter writes the
garment with its targets as morph targets, the armature and skinning, the body and the motion,
the morph weights sampled on every frame (the ratios baked first, so any engine plays the
result), and on the garment's node the database itself (``core.gltf_schema``), so an engine
can drive the morphs live from its own skeleton. The scene is left as it was."""
import os
import sys

import bpy

from ...core import glb, gltf_schema
from .. import garment as garment_model
from .. import interrupts
from ..drive import baking
from ..guard import body_guard
from .errors import PipelineError, Progress
from .scene import check_writable, written_whole

PROPERTY = "kimono_database"  # the garment's custom property the exporter writes as its node's extras


def morph_indices(garment):
    """Target name -> index among the morph targets Blender's exporter writes: the shape keys in
    order, the reference key left out."""
    key = garment.data.shape_keys
    blocks = [b.name for b in key.key_blocks if b != key.reference_key]
    return {name: index for index, name in enumerate(blocks)}


def export_gltf(scene, garment, frames, out, overwrite=False):
    """Write ``garment`` (and the armature, body and everything visible) with its motion over
    ``frames`` to the binary glTF ``out``. The path written."""
    import addon_utils

    if not out.lower().endswith(".glb"):
        raise PipelineError(f"{out}: the glTF is written as one binary file: give a .glb name")
    check_writable(out, overwrite)
    start, end, step = frames
    database = garment_model.database_with_keys(garment)
    indices = morph_indices(garment)
    extras = gltf_schema.database_extras(database, indices)
    addon_utils.enable("io_scene_gltf2", default_set=False)
    enabled = garment_model.setting(garment, "enabled")
    saved = (scene.frame_start, scene.frame_end, scene.frame_step, scene.frame_current, enabled)
    baked = False
    try:
        if enabled or not baking.baked_fcurves(garment):  # not baked already by the user
            baking.bake(bpy.context, garment, start, end, step,
                        progress=Progress(f"sample {garment.name}", (end - start) // step + 1))
            baked = True
        garment[PROPERTY] = extras
        scene.frame_start, scene.frame_end, scene.frame_step = start, end, step
        with written_whole(out, ".glb") as temporary:  # the exporter would add .glb to another name
            bpy.ops.export_scene.gltf(filepath=temporary, export_format="GLB", use_visible=True, export_extras=True,
                                      export_animations=True, export_animation_mode="SCENE", export_force_sampling=True,
                                      export_frame_range=True, export_frame_step=step, export_optimize_animation_size=False,
                                      export_morph=True, export_morph_animation=True, export_skins=True, export_yup=True,
                                      export_current_frame=False, export_rest_position_armature=True)
            interrupts.check()  # Ctrl-C during the export (the bake checks its own frames): nothing is kept
            _check_written(temporary, garment, indices)
    except RuntimeError as error:
        raise PipelineError(f"Blender's glTF exporter failed: {str(error).strip().splitlines()[-1]}") from None
    finally:
        if PROPERTY in garment.keys():
            del garment[PROPERTY]
        if baked:
            baking.clear(garment)
        scene.frame_start, scene.frame_end, scene.frame_step = saved[:3]
        garment_model.configure(garment, enabled=saved[4])
        scene.frame_set(saved[3])
    if body_guard.guard_modifiers(garment):
        # glTF carries no modifiers but the armature: an engine shows the garment unguarded (docs/web.md).
        print(f"warning: {out}: the body guard of {garment.name!r} (geometry nodes and modifiers) is not in the "
              "file: an engine shows the garment without it, so the body can show through", file=sys.stderr)
    print(f"wrote {out}: {garment.name!r} with {len(indices)} morph targets, frames {start}-{end}", file=sys.stderr)
    return out


def _check_written(path, garment, indices):
    """The file holds the garment's morph targets under the names and in the order the database
    extras say (an exporter that orders them otherwise would make the engine drive the wrong ones)."""
    document, _ = glb.read(path)
    names = [m.get("extras", {}).get("targetNames") for m in document.get("meshes", [])]
    expected = sorted(indices, key=indices.get)
    if expected not in names:
        raise PipelineError(f"{os.path.basename(path)}: the exporter did not write {garment.name!r}'s shape keys as its "
                            "morph targets in order")
