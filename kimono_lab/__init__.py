"""The lab: measurement, asset building, rendering helpers and what-ifs around the add-on.

Never shipped in the extension. ``scripts/*.py`` are its entry points; its modules import the
add-on (``kimono_addon``) and each other, never a script.
"""
