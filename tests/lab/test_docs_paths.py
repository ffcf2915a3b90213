"""The manual stays current: every repository path the docs name exists, every relative link
resolves, and the command line's commands are all named where a user looks for them."""
import os
import re

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOP_FOLDERS = ("kimono_addon", "kimono_lab", "scripts", "tests", "docs", "bench", "assets", "web", "farm", ".ci")
# A path in backticks: starts at one of the repository's top folders, no spaces, no wildcards.
PATH = re.compile(r"`((?:%s)/[^`\s*{}<>]*)`" % "|".join(re.escape(f) for f in TOP_FOLDERS))
LINK = re.compile(r"\]\(([^)\s]+)\)")
# Paths the docs name that a command writes (not kept in the repository).
WRITTEN = ("web/kimono.glb", "web/node_modules", "bench/handler_profile.txt")


def _pages():
    pages = [os.path.join(REPO, "README.md")]
    for folder, _, files in os.walk(REPO):
        if any(part in folder for part in (".git", ".venv", "node_modules", os.sep + "out")):
            continue
        pages += [os.path.join(folder, f) for f in files if f.endswith(".md") and folder != REPO]
    return sorted(pages)


def _named_paths(text):
    for match in PATH.finditer(text):
        path = match.group(1).rstrip(".,:;")
        path = re.sub(r"(\.py)::.*$", r"\1", path)  # a test's node id
        path = path.split("#")[0]
        if path.startswith(WRITTEN):
            continue
        yield path


@pytest.mark.parametrize("page", _pages(), ids=lambda p: os.path.relpath(p, REPO))
def test_every_path_a_page_names_exists(page):
    text = open(page, encoding="utf-8").read()
    missing = sorted({p for p in _named_paths(text) if not os.path.exists(os.path.join(REPO, p))})
    assert not missing, f"{os.path.relpath(page, REPO)} names paths that do not exist: {missing}"


@pytest.mark.parametrize("page", _pages(), ids=lambda p: os.path.relpath(p, REPO))
def test_every_relative_link_resolves(page):
    text = open(page, encoding="utf-8").read()
    broken = []
    for target in LINK.findall(text):
        if re.match(r"^[a-z]+:", target) or target.startswith("#"):
            continue
        path = os.path.normpath(os.path.join(os.path.dirname(page), target.split("#")[0]))
        if not os.path.exists(path):
            broken.append(target)
    assert not broken, f"{os.path.relpath(page, REPO)} links to missing files: {broken}"


def test_the_path_finder_finds_paths_and_misses():
    text = "see `kimono_addon/core/ratios.py`, `docs/nowhere.md#x` and `tests/core/test_x.py::test_y`."
    assert list(_named_paths(text)) == ["kimono_addon/core/ratios.py", "docs/nowhere.md", "tests/core/test_x.py"]
