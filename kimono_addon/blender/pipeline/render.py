"""Rendering a driven scene: the engine and its settings, a camera and light where the scene has
none, PNG frames, and an MP4 joined by Blender's own sequencer."""
import math
import os

import bpy

from .. import compat, interrupts
from .. import garment as garment_model
from .errors import PipelineError, Progress
from .scene import check_writable, written_whole

ENGINES = tuple(compat.ENGINE_IDS)


Interrupted = interrupts.Interrupted  # the command line's name for a stop (every command's: ``interrupts``)


def skinning_only(garments):
    """Skinning alone, for comparison: live driving off, every target at 0 and the body guard
    off (what the garment does without this add-on)."""
    for garment in garments:
        garment_model.configure(garment, enabled=False, guard_viewport="OFF", guard_render="OFF")
        for name in garment_model.target_names(garment):
            garment.data.shape_keys.key_blocks[name].value = 0.0


def set_engine(scene, name):
    identifier = compat.set_engine(scene, name)
    if identifier is None:
        raise PipelineError(f"render engine {name} is not available in this Blender")
    return identifier


def configure(scene, engine="CYCLES", resolution=(640, 480), samples=16):
    set_engine(scene, engine)
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.film_transparent = False
    if engine == "CYCLES":
        scene.cycles.device = "CPU"
        scene.cycles.samples = samples
        scene.cycles.use_denoising = samples < 64 and _denoiser_available()
        scene.cycles.max_bounces = 4
    elif engine == "EEVEE":
        scene.eevee.taa_render_samples = samples


def _denoiser_available():
    return bool(getattr(bpy.app.build_options, "openimagedenoise", False))


def add_framing_camera(scene, objects, name="KimonoCamera", offset=(0.35, -1.9, 0.15)):
    """A 50 mm camera looking at the objects' bounding box from ``offset`` (in box diagonals)."""
    from mathutils import Vector

    corners = [obj.matrix_world @ Vector(c) for obj in objects for c in obj.bound_box]
    low = Vector([min(c[i] for c in corners) for i in range(3)])
    high = Vector([max(c[i] for c in corners) for i in range(3)])
    centre, size = (low + high) / 2, max((high - low).length, 0.1)
    camera = bpy.data.objects.new(name, bpy.data.cameras.new(name))
    scene.collection.objects.link(camera)
    camera.data.lens = 50
    camera.location = centre + Vector(offset) * size
    camera.rotation_euler = (centre - camera.location).to_track_quat("-Z", "Y").to_euler()
    scene.camera = camera
    return camera


def ensure_camera_and_light(scene, garments):
    """A scene without a camera gets one framing the garments from the front, and a light."""
    if scene.camera is None:
        add_framing_camera(scene, garments)
    if not any(o.type == "LIGHT" for o in scene.objects):
        light = bpy.data.objects.new("KimonoLight", bpy.data.lights.new("KimonoLight", "SUN"))
        light.data.energy = 3.0
        light.rotation_euler = (math.radians(50), math.radians(10), math.radians(30))
        scene.collection.objects.link(light)
    if scene.world is None:
        set_world_color(scene, (0.05, 0.05, 0.06), "KimonoWorld")


def set_world_color(scene, color, name="KimonoWorld"):
    """Give ``scene`` a plain background of ``color`` (made if it has no world), the same in
    every Blender: 4.x renders a world without nodes in its colour, but 5.0 gives every world a
    Background node of its own default grey, so the colour goes on that node too."""
    world = scene.world or bpy.data.worlds.new(name)
    scene.world = world
    world.color = color  # Workbench and the viewport read this
    if world.node_tree is None:
        world.use_nodes = True  # 4.x; from 5.0 every world already has its nodes
    background = next(n for n in world.node_tree.nodes if n.type == "BACKGROUND")
    background.inputs["Color"].default_value = (*color, 1.0)
    return world


def simulate_physics(scene, end):
    """Cloth needs every frame in order: run the simulation up to ``end`` before rendering."""
    caches = [m.point_cache for o in scene.objects for m in o.modifiers if m.type in {"CLOTH", "SOFT_BODY"}]
    if not caches:
        return
    start = min(c.frame_start for c in caches)
    progress = Progress("simulate frame", end - start + 1)
    for done, frame in enumerate(range(start, end + 1)):
        scene.frame_set(frame)
        interrupts.check()
        progress(done + 1)


def render_frames(scene, garments, frames, out_dir, prefix="frame_", overwrite=False, mp4=None):
    """PNG frames ``out_dir/PREFIX0001.png`` of ``frames`` (start, end, step), checked writable
    before the first is rendered, and an MP4 of them when ``mp4`` is given. Their paths."""
    start, end, step = frames
    ensure_camera_and_light(scene, garments)
    os.makedirs(out_dir, exist_ok=True)
    planned = []
    for frame in range(start, end + 1, step):
        path = os.path.join(out_dir, f"{prefix}{frame:04d}.png")
        check_writable(path, overwrite)
        planned.append((frame, path))
    if mp4:
        check_writable(mp4, overwrite)
    with interrupts.watch():
        simulate_physics(scene, end)
        progress = Progress("render frame", len(planned))
        use_extension = scene.render.use_file_extension
        scene.render.use_file_extension = False  # the partial name is written as given
        try:
            for done, (frame, path) in enumerate(planned):
                scene.frame_set(frame)
                interrupts.check()
                with written_whole(path) as temporary:
                    scene.render.filepath = temporary
                    bpy.ops.render.render(write_still=True)
                    interrupts.check()  # Ctrl-C during the render: this frame is not kept
                progress(done + 1, note=os.path.basename(path))
        finally:
            scene.render.use_file_extension = use_extension
        paths = [p for _, p in planned]
        if mp4:
            with written_whole(mp4) as temporary:
                encode_mp4(paths, temporary, scene.render.fps)
                interrupts.check()  # Ctrl-C during the encoding: the MP4 is not kept, the frames are
        shown = f"{os.path.join(out_dir, prefix)}{planned[0][0]:04d}-{planned[-1][0]:04d}.png" if planned else out_dir
        print(f"wrote {len(paths)} frames, {shown}" + (f", and {mp4}" if mp4 else ""))
    return paths


def encode_mp4(frame_paths, out_path, fps):
    """Join PNG frames into an H.264 MP4 with Blender's own sequencer and FFmpeg."""
    scene = bpy.data.scenes.new("KimonoEncode")
    try:
        scene.render.fps = fps
        editor = scene.sequence_editor_create()
        strip = compat.sequencer_strips(editor).new_image("frames", frame_paths[0], channel=1, frame_start=1)
        for path in frame_paths[1:]:
            strip.elements.append(os.path.basename(path))
        image = bpy.data.images.load(frame_paths[0])
        scene.render.resolution_x, scene.render.resolution_y = image.size
        bpy.data.images.remove(image)
        scene.frame_start, scene.frame_end = 1, len(frame_paths)
        compat.set_video_output(scene.render.image_settings)
        scene.render.ffmpeg.format = "MPEG4"
        scene.render.ffmpeg.codec = "H264"
        scene.render.ffmpeg.constant_rate_factor = "HIGH"
        scene.render.filepath = os.path.abspath(out_path)
        scene.render.use_file_extension = False
        bpy.ops.render.render(animation=True, scene=scene.name)
    finally:
        bpy.data.scenes.remove(scene)
