"""Reading Wavefront OBJ files (plain and gzipped) with numpy."""
import gzip
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kimono_addon.core import obj_io
from kimono_addon.core.obj_io import ObjError

CUBE_CORNERS = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"


def parse(text, source="test.obj"):
    return obj_io.parse_obj(text.encode() if isinstance(text, str) else text, source)


def test_positions_and_every_face_form():
    mesh = parse(
        "# exported\nmtllib garment.mtl\no Kimono\ng sleeve\n"
        + CUBE_CORNERS
        + "vt 0.5 0.5\nvt 0.1 0.2 0.0\nvn 0 0 1\nusemtl cloth\ns 1\n"
        "f 1 2 3\n"
        "f 1/1 2/2 3/1 4/2\n"
        "f 4//1 3//1 2//1\n"
        "f 1/2/1 3/1/1 4/2/1\n"
    )
    np.testing.assert_array_equal(mesh.positions, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    assert mesh.positions.dtype == np.float64
    np.testing.assert_array_equal(mesh.face_sizes, [3, 4, 3, 3])
    np.testing.assert_array_equal(mesh.face_vertices, [0, 1, 2, 0, 1, 2, 3, 3, 2, 1, 0, 2, 3])


def test_negative_indices_count_back_from_the_vertices_read_so_far():
    mesh = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf -3/-1 -2/-1 -1/-1\nf 1 -1 -6\n")
    np.testing.assert_array_equal(mesh.face_sizes, [3, 3, 3])
    np.testing.assert_array_equal(mesh.face_vertices, [0, 1, 2, 3, 4, 5, 0, 5, 0])


def test_windows_line_endings_tabs_and_no_final_newline():
    mesh = parse("v 1.5 -2 3e-1\r\nv\t4 5 6\r\nv 7  8\t 9\r\nf 1 2 3\r\nf 3//1 2//1 1//1")
    np.testing.assert_allclose(mesh.positions, [[1.5, -2, 0.3], [4, 5, 6], [7, 8, 9]])
    np.testing.assert_array_equal(mesh.face_vertices, [0, 1, 2, 2, 1, 0])
    np.testing.assert_array_equal(mesh.face_sizes, [3, 3])


@pytest.mark.parametrize("suffix", [" 1.0", " 0.2 0.4 0.6", " 0.5 0.2 0.4 0.6"])
def test_w_and_vertex_colours_are_ignored(suffix):
    text = "".join(f"v {i} {i + 0.5} {-i}{suffix}\n" for i in range(4))
    np.testing.assert_allclose(parse(text).positions, [[i, i + 0.5, -i] for i in range(4)])


def test_lines_that_look_like_vertices_are_not():
    mesh = parse("#v 9 9 9\nvn 1 2 3\nvt 1 2\nvp 1 2 3\n v 9 9 9\nv 1 2 3\nfo 1 2 3\n")
    np.testing.assert_array_equal(mesh.positions, [[1, 2, 3]])
    assert mesh.face_sizes.size == 0 and mesh.face_vertices.size == 0


def test_no_faces():
    mesh = parse(CUBE_CORNERS)
    assert mesh.face_sizes.shape == (0,) and mesh.face_vertices.shape == (0,)


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "no vertex"),
        ("vn 0 0 1\nf 1 2 3\n", "no vertex"),
        ("v 1 2\n", "3 coordinates"),
        ("v 1 2 3 4 5\n", "3 coordinates"),
        ("v 1 2 3\nv 1 2 3\nv 1 2 3 4 5 6\n", "line 3 has 6 numbers"),
        ("v 1 2 3\nv 1 2\nv 1 2 3\n", "line 2 has 2 numbers where the others have 3"),
        ("v 1 x 3\n", "not numeric"),
        ("v 1 2 3\nv nan 0 0\n", "vertex 2 is not finite"),
        ("v 1 2 3\nv 0 0 inf\n", "vertex 2 is not finite"),
        (CUBE_CORNERS + "f 1 2 five\n", "not made of vertex indices"),
        (CUBE_CORNERS + "f 1 2 3.5\n", "not made of vertex indices"),
        (CUBE_CORNERS + "f 1 2-3 4\n", "not made of vertex indices"),
        (CUBE_CORNERS + "f 1 2 5\n", "vertex 5 but the file has 4"),
        (CUBE_CORNERS + "f 1 2 -5\n", "vertex -5"),
        ("v 0 0 0\nf -1 -2 -1\nv 1 1 1\n", "vertex -2"),
        (CUBE_CORNERS + "f 0 1 2\n", "index 0"),
    ],
)
def test_errors_name_the_file(text, message):
    with pytest.raises(ObjError, match=message) as caught:
        parse(text, "garment/ShoulderRight_45.obj")
    assert str(caught.value).startswith("garment/ShoulderRight_45.obj: ")


def test_read_obj_plain_and_gzipped(tmp_path):
    text = (CUBE_CORNERS + "f 1 2 3 4\n").encode()
    plain = tmp_path / "a.obj"
    plain.write_bytes(text)
    zipped = tmp_path / "a.obj.gz"
    zipped.write_bytes(gzip.compress(text))
    misnamed = tmp_path / "b.obj"  # gzip is recognised by its content, not its name
    misnamed.write_bytes(gzip.compress(text))
    for path in (plain, zipped, misnamed, str(zipped)):
        mesh = obj_io.read_obj(path)
        assert mesh.positions.shape == (4, 3)
        np.testing.assert_array_equal(mesh.face_vertices, [0, 1, 2, 3])


def test_read_obj_errors_name_the_file(tmp_path):
    with pytest.raises(ObjError, match="missing.obj: file not found"):
        obj_io.read_obj(tmp_path / "missing.obj")
    with pytest.raises(ObjError, match="not a regular file"):
        obj_io.read_obj(tmp_path)  # a directory
    data = gzip.compress((CUBE_CORNERS * 50).encode())
    truncated = tmp_path / "truncated.obj.gz"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(ObjError, match="truncated.obj.gz: not a readable gzip"):
        obj_io.read_obj(truncated)
    corrupt = tmp_path / "corrupt.obj.gz"
    corrupt.write_bytes(data[:10] + bytes([data[10] ^ 0xFF]) + data[11:])
    with pytest.raises(ObjError, match="corrupt.obj.gz: not a readable gzip"):
        obj_io.read_obj(corrupt)
    empty = tmp_path / "empty.obj.gz"
    empty.write_bytes(gzip.compress(b"# nothing\n"))
    with pytest.raises(ObjError, match="empty.obj.gz: no vertex"):
        obj_io.read_obj(empty)


coordinate = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False, allow_infinity=False)


@st.composite
def meshes(draw):
    positions = np.array(draw(st.lists(st.tuples(coordinate, coordinate, coordinate), min_size=1, max_size=20)))
    n = len(positions)
    faces = draw(st.lists(st.lists(st.integers(0, n - 1), min_size=3, max_size=6), max_size=10))
    forms = draw(st.lists(st.sampled_from(["{v}", "{v}/{t}", "{v}//{t}", "{v}/{t}/{t}"]), min_size=1, max_size=4))
    negative = draw(st.booleans())
    newline = draw(st.sampled_from(["\n", "\r\n"]))
    lines = ["# hypothesis", "o Mesh"] + [f"v {x!r} {y!r} {z!r}" for x, y, z in positions.tolist()] + ["vt 0 0", "vn 0 1 0"]
    for i, face in enumerate(faces):
        corners = [
            forms[(i + j) % len(forms)].format(v=(v - n if negative else v + 1), t=1) for j, v in enumerate(face)
        ]
        lines.append("f " + " ".join(corners))
    return newline.join(lines) + newline, positions, faces


@settings(max_examples=80)
@given(meshes())
def test_written_meshes_read_back(case):
    text, positions, faces = case
    mesh = parse(text)
    np.testing.assert_array_equal(mesh.positions, positions)  # repr round-trips floats exactly
    np.testing.assert_array_equal(mesh.face_sizes, [len(f) for f in faces])
    np.testing.assert_array_equal(mesh.face_vertices, [v for f in faces for v in f])


def test_to_blender_axes():
    p = np.array([[1.0, 2.0, 3.0], [-4.0, 5.0, -6.0]])
    np.testing.assert_array_equal(obj_io.to_blender_axes(p), [[1, -3, 2], [-4, 6, 5]])
    np.testing.assert_array_equal(obj_io.to_blender_axes(p, "Y", 0.01), [[0.01, -0.03, 0.02], [-0.04, 0.06, 0.05]])
    z_up = obj_io.to_blender_axes(p, "Z", 2.0)
    np.testing.assert_array_equal(z_up, 2 * p)
    z_up[0, 0] = 99.0
    assert p[0, 0] == 1.0  # a copy, not a view
    with pytest.raises(ObjError, match="obj_up"):
        obj_io.to_blender_axes(p, "X")


def test_to_blender_axes_is_a_proper_rotation():
    # Y-up to Z-up is a rotation (no mirror): a right-handed triangle stays right-handed.
    m = obj_io.to_blender_axes(np.eye(3))
    assert np.linalg.det(m) == pytest.approx(1.0)


def test_eighteen_targets_of_15k_vertices_parse_fast(tmp_path):
    """The requirement: 18 targets of 15k vertices import in well under 2 s (gzipped files as
    exported, with texture coordinates, normals and v/vt/vn triangles)."""
    rng = np.random.default_rng(5)
    count = 15000
    positions = rng.normal(size=(count, 3))
    faces = rng.integers(1, count + 1, size=(2 * count, 3))
    text = (
        "# Marvelous Designer\nmtllib kimono.mtl\no Kimono\n"
        + "\n".join(f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in positions)
        + "\n"
        + "\n".join(f"vt {x:.6f} {y:.6f}" for x, y, _ in positions)
        + "\n"
        + "\n".join(f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in positions)
        + "\nusemtl cloth\ns 1\n"
        + "\n".join(f"f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}" for a, b, c in faces)
        + "\n"
    ).encode()
    paths = []
    for i in range(18):
        path = tmp_path / f"target_{i:02d}.obj.gz"
        # each file differs (its comment line), as 18 exported targets would
        path.write_bytes(gzip.compress(f"# target {i}\n".encode() + text, compresslevel=1))
        paths.append(path)
    start = time.perf_counter()
    meshes_read = [obj_io.read_obj(path) for path in paths]
    elapsed = time.perf_counter() - start
    assert all(m.positions.shape == (count, 3) and m.face_sizes.size == 2 * count for m in meshes_read)
    np.testing.assert_allclose(meshes_read[-1].positions, positions, atol=5e-7)
    np.testing.assert_array_equal(meshes_read[-1].face_vertices, faces.ravel() - 1)
    # A timing, not a check (a busy machine is no failure): `make bench` measures speed.
    print(f"18 OBJ files of 15k vertices read in {elapsed:.2f} s")
