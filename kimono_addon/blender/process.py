"""Ending a process that ran the add-on: what the command line and every lab script end with."""
import os
import sys

import bpy


def exit_process(code):
    """End the process. With the bpy wheel, skip Python's own shutdown: the 4.2 wheel crashes and
    the 4.5 wheel can hang in it once add-on classes or handlers were registered, after our work
    is done and written. Inside Blender, leave exiting to Blender."""
    sys.stdout.flush()
    sys.stderr.flush()
    if not bpy.app.binary_path:
        os._exit(code)
    if code:
        sys.exit(code)
