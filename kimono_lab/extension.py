"""Build and validate the installable extension zip with the ``blender_ext.py`` that ships in
Blender (and in the bpy wheel), without a Blender binary.

The repository keeps ``blender_manifest.toml`` at its top level and the code in ``kimono_addon/``;
an extension wants both side by side, so they are staged together first.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import tomllib

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def blender_ext_path():
    import importlib.util

    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        sys.exit("the bpy wheel is not installed in this Python: run 'make venv'")
    root = spec.submodule_search_locations[0]
    for folder in sorted(os.listdir(root)):
        candidate = os.path.join(root, folder, "scripts", "addons_core", "bl_pkg", "cli", "blender_ext.py")
        if os.path.isfile(candidate):
            return candidate
    sys.exit(f"blender_ext.py not found in the bpy wheel under {root}")


def build(output_dir):
    with open(os.path.join(REPO, "blender_manifest.toml"), "rb") as handle:
        manifest = tomllib.load(handle)
    tool = blender_ext_path()
    with tempfile.TemporaryDirectory() as staging:
        source = os.path.join(staging, manifest["id"])
        shutil.copytree(os.path.join(REPO, "kimono_addon"), source,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        shutil.copy(os.path.join(REPO, "blender_manifest.toml"), source)
        os.makedirs(output_dir, exist_ok=True)
        zip_path = os.path.join(output_dir, f"{manifest['id']}-{manifest['version']}.zip")
        subprocess.run([sys.executable, tool, "build", "--source-dir", source, "--output-filepath", zip_path], check=True)
    subprocess.run([sys.executable, tool, "validate", zip_path], check=True)
    return zip_path


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--output-dir", default=os.path.join(REPO, "dist"))
    print(build(parser.parse_args().output_dir))


if __name__ == "__main__":
    main()
