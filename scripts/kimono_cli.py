"""Kimono shape keys from the command line, with the bpy wheel or a Blender binary:

    python scripts/kimono_cli.py COMMAND ARGS
    blender --background [SCENE.blend] --python scripts/kimono_cli.py -- COMMAND ARGS

Where the extension is installed, Blender's own ``blender -c kimono COMMAND ARGS`` runs the same
code (``kimono_addon.blender.cli``) without this repository. Commands: build, evaluate, render,
bake; ``--help`` lists their arguments.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_addon.blender import cli  # noqa: E402

if __name__ == "__main__":
    cli.exit_process(cli.main(cli.own_arguments(sys.argv), prog="kimono_cli.py"))
