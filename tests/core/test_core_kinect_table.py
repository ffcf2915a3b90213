"""Kinect v2 recordings as tables: parsing, holding broken tracking, resampling to the frame rate."""
import math

import numpy as np
import pytest

from kimono_addon.core import kinect_table as kt


def _write(path, header, rows):
    path.write_text(",".join(header) + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    return path


def _header(joints, quats=(), states=()):
    cols = ["time"]
    for j in joints:
        cols += [f"{j}.{a}" for a in "xyz"]
        if j in quats:
            cols += [f"{j}.q{a}" for a in "wxyz"]
        if j in states:
            cols.append(f"{j}.state")
    return cols


def test_all_25_joint_types_are_known_and_unique():
    assert len(kt.JOINT_TYPES) == 25 == len(set(kt.JOINT_TYPES))


def test_irregular_timestamps_are_resampled_linearly_at_the_frame_rate(tmp_path):
    times = [0.0, 0.03, 0.07, 0.1, 0.16, 0.2]
    rows = [[t, t * 10, 1.0, -t] for t in times]
    rec = kt.read_csv(_write(tmp_path / "k.csv", _header(["ElbowLeft"]), list(reversed(rows))))
    frame_times, positions, _ = kt.resample(rec, 25)
    np.testing.assert_allclose(frame_times, np.arange(6) / 25)
    np.testing.assert_allclose(positions["ElbowLeft"][:, 0], frame_times * 10, atol=1e-12)
    np.testing.assert_allclose(positions["ElbowLeft"][:, 2], -frame_times, atol=1e-12)


def test_missing_nan_and_not_tracked_samples_are_held_not_passed_on(tmp_path):
    header = _header(["ShoulderRight"], quats=["ShoulderRight"], states=["ShoulderRight"])
    q = [1, 0, 0, 0]
    rows = [
        [0.0, "", "", "", "", "", "", "", 2],            # missing before the first good one
        [0.1, 1.0, 2.0, 3.0, *q, 2],
        [0.2, "nan", 2.0, 3.0, *q, 2],                   # NaN
        [0.3, 9.0, 9.0, 9.0, *q, 0],                     # not tracked
        [0.4, 2.0, 2.0, 3.0, *q, 2],
    ]
    rec = kt.read_csv(_write(tmp_path / "k.csv", header, rows))
    frame_times, positions, orientations = kt.resample(rec, 10)
    x = positions["ShoulderRight"][:, 0]
    np.testing.assert_allclose(x, [1.0, 1.0, 1.0, 1.0, 2.0])
    assert np.all(np.isfinite(positions["ShoulderRight"])) and np.all(np.isfinite(orientations["ShoulderRight"]))


def test_orientations_interpolate_on_the_short_arc_and_stay_unit(tmp_path):
    header = _header(["ElbowRight"], quats=["ElbowRight"])
    half = math.sqrt(0.5)
    rows = [[0.0, 0, 0, 0, 1, 0, 0, 0], [1.0, 0, 0, 0, -half, 0, 0, -half]]  # -q: the short way is 90 degrees
    rec = kt.read_csv(_write(tmp_path / "k.csv", header, rows))
    _, _, orientations = kt.resample(rec, 2)
    q = orientations["ElbowRight"]
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0)
    assert abs(q[1, 0]) > 0.9  # halfway is 45 degrees, not 135


def test_bone_directions_are_in_blender_axes_person_facing_minus_y():
    # The person's right hand is at the sensor's left (+x in Kinect space): Blender -X.
    positions = {"ShoulderRight": np.array([[0.2, 1.4, 2.0]]), "ElbowRight": np.array([[0.5, 1.4, 2.0]]),
                 "SpineBase": np.array([[0.0, 1.0, 2.0]]), "SpineMid": np.array([[0.0, 1.2, 2.0]])}
    d = kt.bone_directions(positions)
    np.testing.assert_allclose(d["ShoulderRight"][0], [-1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(d["SpineBase"][0], [0.0, 0.0, 1.0], atol=1e-12)
    assert np.linalg.det(kt.KINECT_TO_BLENDER) == pytest.approx(1.0)


def test_bad_tables_are_clear_errors(tmp_path):
    with pytest.raises(kt.KinectTableError, match="no 'time' column"):
        kt.read_csv(_write(tmp_path / "a.csv", ["t", "Head.x"], [[0, 1]]))
    with pytest.raises(kt.KinectTableError, match="no joint columns"):
        kt.read_csv(_write(tmp_path / "b.csv", ["time", "foo"], [[0, 1]]))
    with pytest.raises(kt.KinectTableError, match="not a number"):
        kt.read_csv(_write(tmp_path / "c.csv", _header(["Head"]), [[0, "x", 1, 2]]))
    rec = kt.read_csv(_write(tmp_path / "d.csv", _header(["Head"]), [[0, "", "", ""], [1, "nan", 1, 1]]))
    with pytest.raises(kt.KinectTableError, match="no good sample"):
        kt.resample(rec, 24)


def test_bone_frames_take_the_childs_orientation_along_the_joints_direction():
    from kimono_addon.core import quaternion as qn

    positions = {"ShoulderRight": np.array([[0.2, 1.4, 2.0], [0.2, 1.4, 2.0]]),
                 "ElbowRight": np.array([[0.5, 1.4, 2.0], [0.2 + 0.3 * math.cos(0.5), 1.4 - 0.3 * math.sin(0.5), 2.0]])}
    # Orientation frames with y along Kinect +x, the second one a little off the positions' direction.
    base = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    q = np.stack([qn.from_matrix(base), qn.from_matrix(qn.to_matrix(qn.from_axis_angle([0, 0, 1], -0.45)) @ base)])
    frames = kt.bone_frames(positions, {"ElbowRight": q})
    assert set(frames) == {"ShoulderRight"}
    m = frames["ShoulderRight"]
    np.testing.assert_allclose(m[..., :, 1], kt.bone_directions(positions)["ShoulderRight"], atol=1e-12)
    np.testing.assert_allclose(m @ np.swapaxes(m, -1, -2), np.broadcast_to(np.eye(3), m.shape), atol=1e-12)
    assert np.allclose(np.linalg.det(m), 1.0)


def _arm_rows(count=41, change=None):
    """ShoulderRight -> ElbowRight, the elbow with orientations, one row per 1/30 s."""
    rows = []
    for i in range(count):
        row = [i / 30.0, 0.2, 1.4, 2.0, 0.2 + 0.25 * math.cos(i / 10), 1.4 - 0.25 * math.sin(i / 10), 2.0, 1, 0, 0, 0]
        rows.append(change(i, row) if change else row)
    return rows


ARM = ["time", "ShoulderRight.x", "ShoulderRight.y", "ShoulderRight.z", "ElbowRight.x", "ElbowRight.y", "ElbowRight.z",
       "ElbowRight.qw", "ElbowRight.qx", "ElbowRight.qy", "ElbowRight.qz"]


def _read_and_resample(path):
    recording = kt.read_csv(path)
    frame_times, positions, orientations = kt.resample(recording, 24)
    return frame_times, positions, orientations, kt.bone_directions(positions)


def test_hostile_tables_are_held_or_one_error_naming_the_file_and_the_joint(tmp_path):
    # A zero orientation in one row, and a position of 1e308: held, every number finite.
    def broken(i, row):
        if i == 5:
            row[7:11] = [0, 0, 0, 0]
        if i == 9:
            row[4] = 1e308
        return row
    _, positions, orientations, directions = _read_and_resample(_write(tmp_path / "held.csv", ARM, _arm_rows(change=broken)))
    assert all(np.all(np.isfinite(v)) for v in (*positions.values(), *orientations.values(), *directions.values()))
    # The elbow on the shoulder in every row: no bone direction at all.
    same = _write(tmp_path / "same.csv", ARM, _arm_rows(change=lambda i, row: row[:4] + row[1:4] + row[7:]))
    with pytest.raises(kt.KinectTableError, match="ShoulderRight to ElbowRight .*same place in every row"):
        _read_and_resample(same)
    # One mistyped time: a 41-row table asking for millions of frames.
    typo = _write(tmp_path / "typo.csv", ARM, _arm_rows(change=lambda i, row: [100000.0] + row[1:] if i == 20 else row))
    with pytest.raises(kt.KinectTableError, match="typo.csv: the times span .* at most 100,000 .*mistyped"):
        _read_and_resample(typo)
    early = _write(tmp_path / "early.csv", ARM, _arm_rows(change=lambda i, row: [-1e9] + row[1:] if i == 0 else row))
    with pytest.raises(kt.KinectTableError, match="early.csv: row 2: time -1e\\+09 is not a time in seconds"):
        _read_and_resample(early)
    # A column that is all NaN names the joint and the file.
    lost = _write(tmp_path / "lost.csv", ARM, _arm_rows(change=lambda i, row: row[:4] + ["nan"] * 3 + row[7:]))
    with pytest.raises(kt.KinectTableError, match="lost.csv: joint ElbowRight has no good sample"):
        _read_and_resample(lost)
    binary = tmp_path / "binary.csv"
    binary.write_bytes(bytes(range(256)))
    with pytest.raises(kt.KinectTableError, match="binary.csv: not a text table"):
        kt.read_csv(binary)
    latin = tmp_path / "latin.csv"
    latin.write_bytes("time,é\n\xff\n".encode("latin-1"))
    with pytest.raises(kt.KinectTableError, match="latin.csv: not a text table in UTF-8"):
        kt.read_csv(latin)
