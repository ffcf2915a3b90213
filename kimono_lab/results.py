"""Writing the lab's measurements: JSON files written whole (a partial name, then renamed)."""
import json
import os


def write_json(path, data, sort_keys=False):
    with open(path + ".tmp", "w") as handle:
        json.dump(data, handle, indent=1, sort_keys=sort_keys)
        handle.write("\n")
    os.replace(path + ".tmp", path)


def command(script, argv, drop=()):
    """The command line that made a measurement, for its JSON: ``python scripts/SCRIPT`` and
    ``argv`` without the options in ``drop`` (where the output goes, not what was measured),
    whether given as ``--out PATH`` or ``--out=PATH``."""
    kept, skip = [], False
    for word in argv:
        if skip:
            skip = False
            continue
        name = word.partition("=")[0]
        if name in drop:
            skip = "=" not in word
            continue
        kept.append(word)
    return " ".join(["python scripts/" + script] + kept)
