"""Small Workbench renders (front + side) for checking the assets by eye."""
import math
import os


def setup_render(bpy, res=480):
    scene = bpy.context.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x = res
    scene.render.resolution_y = res
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    sh = scene.display.shading
    sh.light = "STUDIO"
    sh.color_type = "MATERIAL"
    sh.show_shadows = False
    sh.show_cavity = True
    sh.cavity_type = "WORLD"
    sh.show_object_outline = True
    scene.render.image_settings.file_format = "PNG"
    cam = bpy.data.objects.get("CheckCam")
    if cam is None:
        cd = bpy.data.cameras.new("CheckCam")
        cd.type = "ORTHO"
        cd.ortho_scale = 1.9
        cam = bpy.data.objects.new("CheckCam", cd)
        scene.collection.objects.link(cam)
    scene.camera = cam
    return cam


def material(bpy, name, rgba):
    m = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    m.diffuse_color = rgba
    return m


VIEWS = {
    # name: (location, euler)
    "front": ((0.0, -4.0, 0.9), (math.radians(90), 0.0, 0.0)),
    "side": ((4.0, 0.0, 0.9), (math.radians(90), 0.0, math.radians(90))),
    "back": ((0.0, 4.0, 0.9), (math.radians(90), 0.0, math.radians(180))),
}


def render_views(bpy, out_prefix, views=("front", "side")):
    scene = bpy.context.scene
    cam = scene.camera
    paths = []
    for v in views:
        loc, rot = VIEWS[v]
        cam.location = loc
        cam.rotation_euler = rot
        p = f"{out_prefix}_{v}.png"
        os.makedirs(os.path.dirname(p), exist_ok=True)
        scene.render.filepath = p
        bpy.ops.render.render(write_still=True)
        paths.append(p)
    return paths
