"""A stand-in for the ``blender`` binary where only the bpy wheel is installed (the farm tests):
renders a .blend the way a farm worker's plain Blender does, without the add-on, from the
subset of Blender's command line the job template uses:

    python -m kimono_lab.blender_shim -b FILE.blend -o OUT/frame_#### -F PNG -x 1 -s START -e END -a

The arguments are taken in order as Blender takes them; anything else is refused.
"""
import os
import sys


def main(argv):
    import bpy

    args = list(argv)
    scene = None
    while args:
        flag = args.pop(0)
        if flag in ("-b", "--background"):
            path = args.pop(0)
            bpy.ops.wm.open_mainfile(filepath=os.path.abspath(path), load_ui=False)
            scene = bpy.context.scene
        elif flag in ("-o", "--render-output"):
            scene.render.filepath = args.pop(0)
        elif flag in ("-F", "--render-format"):
            scene.render.image_settings.file_format = args.pop(0)
        elif flag in ("-x", "--use-extension"):
            scene.render.use_file_extension = args.pop(0) == "1"
        elif flag in ("-s", "--frame-start"):
            scene.frame_start = int(args.pop(0))
        elif flag in ("-e", "--frame-end"):
            scene.frame_end = int(args.pop(0))
        elif flag in ("-a", "--render-anim"):
            bpy.ops.render.render(animation=True)
        else:
            print(f"blender_shim: unsupported argument {flag!r}", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    code = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)  # the bpy wheel can hang in Python's own shutdown
