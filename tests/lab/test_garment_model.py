"""The garment model stays the one reader and writer of a garment's add-on data: no module of
``kimono_addon/blender`` reads an object's ``kimono`` (``Object.kimono``) but ``garment.py``,
and ``properties.py``, which defines it. Read from the sources, without Blender."""
import ast
import os

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BLENDER = os.path.join(REPO, "kimono_addon", "blender")
OWNERS = {"kimono_addon/blender/garment.py", "kimono_addon/blender/properties.py"}
BY_NAME = {"getattr", "hasattr", "setattr", "delattr"}
# Modules not yet routed through the garment model (none now). Every other module keeps the
# rule, and a test below fails once one of these no longer reads ``kimono``, so that it leaves
# this set.
PENDING = set()


def kimono_reads(source, filename="<source>"):
    """(line, code) of each use of an object's ``kimono`` in ``source``: the attribute, or
    ``getattr``, ``hasattr``, ``setattr`` or ``delattr`` with that name (the add-on's operators,
    ``bpy.ops.kimono``, are no data)."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        if isinstance(node, ast.Attribute) and node.attr == "kimono" and ast.unparse(node.value) != "bpy.ops":
            found.append((node.lineno, ast.unparse(node)))
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in BY_NAME
              and len(node.args) >= 2 and isinstance(node.args[1], ast.Constant) and node.args[1].value == "kimono"):
            found.append((node.lineno, ast.unparse(node)))
    return sorted(found)


def blender_modules():
    """Every module of ``kimono_addon/blender``, repository-relative."""
    for folder, folders, files in os.walk(BLENDER):
        folders[:] = [f for f in folders if f != "__pycache__"]
        for name in files:
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                yield os.path.relpath(path, REPO).replace(os.sep, "/"), path


def test_only_the_garment_model_and_the_properties_read_object_kimono():
    found = {}
    for relative, path in blender_modules():
        if relative in OWNERS or relative in PENDING:
            continue
        with open(path, encoding="utf-8") as handle:
            reads = kimono_reads(handle.read(), relative)
        if reads:
            found[relative] = reads
    assert found == {}, "read a garment's data through kimono_addon/blender/garment.py"


def test_the_owners_and_the_pending_modules_exist_and_read_it():
    # An owner renamed or emptied would leave the rule above holding for nothing; a pending
    # module that reads no more is done, and leaves PENDING.
    for relative in OWNERS | PENDING:
        with open(os.path.join(REPO, relative), encoding="utf-8") as handle:
            assert kimono_reads(handle.read(), relative), relative


def test_the_reader_finds_each_way_in_and_nothing_else():
    source = (
        "settings = garment.kimono\n"
        "names = [t.name for t in obj.kimono.targets]\n"
        "armature = getattr(obj, 'kimono', None)\n"
        "if hasattr(bpy.types.Object, 'kimono'):\n"
        "    pass\n"
        "source = target.kimono_retarget.source\n"
        "bpy.ops.kimono.import_targets(filepath=path)\n"
        "text = 'the garment.kimono settings'\n"
        "value = getattr(obj, 'kimono_retarget', None)\n"
    )
    assert [line for line, _ in kimono_reads(source)] == [1, 2, 3, 4]
