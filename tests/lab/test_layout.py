"""The manual's project layout stays true: every module of the add-on and of the lab is named in
docs/development.md's layout table, and every module named there exists."""
import os
import re

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PACKAGES = ("kimono_addon", "kimono_lab")
ROW = re.compile(r"^\| `([^`]+)` \|(.*)\|\s*$")
NAME = re.compile(r"`([\w/]+\.py)`")


def modules_in_tree():
    """Every module under the packages, repository-relative (package ``__init__.py`` files aside)."""
    found = set()
    for package in PACKAGES:
        for folder, folders, files in os.walk(os.path.join(REPO, package)):
            folders[:] = [f for f in folders if f != "__pycache__"]
            for name in files:
                if name.endswith(".py") and name != "__init__.py":
                    found.add(os.path.relpath(os.path.join(folder, name), REPO).replace(os.sep, "/"))
    return found


def modules_named(text):
    """The modules the layout table names: a row's path when it is a module; in a folder's row,
    each ``name.py`` in backticks, relative to the folder (or to the repository when it starts
    with a package's name)."""
    section = text.split("## Project layout", 1)[1].split("\n## ", 1)[0]
    named = set()
    for line in section.splitlines():
        row = ROW.match(line)
        if row is None:
            continue
        path, what = row.groups()
        if not path.startswith(PACKAGES):
            continue
        if path.endswith(".py"):
            named.add(path)
            continue
        for name in NAME.findall(what):
            named.add(name if name.startswith(PACKAGES) else path.rstrip("/") + "/" + name)
    return named


def test_the_layout_names_every_module_and_only_modules_that_exist():
    with open(os.path.join(REPO, "docs", "development.md"), encoding="utf-8") as handle:
        named = modules_named(handle.read())
    tree = modules_in_tree()
    assert sorted(tree - named) == [], "modules missing from docs/development.md's layout"
    assert sorted(named - tree) == [], "docs/development.md's layout names modules that do not exist"


def test_the_reader_finds_a_rows_modules_and_leaves_other_rows_alone():
    text = ("## Project layout\n\n| path | what |\n| --- | --- |\n"
            "| `kimono_addon/blender/drive/` | `runtime.py` (see `kimono_lab/bench.py`), the `baking` step |\n"
            "| `kimono_addon/blender/cli.py` | the command line, `main` |\n"
            "| `scripts/` | `bench.py` |\n\n## Dependencies\n\n| `kimono_lab/` | `elsewhere.py` |\n")
    assert modules_named(text) == {"kimono_addon/blender/drive/runtime.py", "kimono_lab/bench.py",
                                   "kimono_addon/blender/cli.py"}
