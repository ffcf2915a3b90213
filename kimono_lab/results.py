"""Writing the lab's measurements: JSON files written whole (a partial name, then renamed)."""
import json
import os


def write_json(path, data):
    with open(path + ".tmp", "w") as handle:
        json.dump(data, handle, indent=1)
        handle.write("\n")
    os.replace(path + ".tmp", path)
