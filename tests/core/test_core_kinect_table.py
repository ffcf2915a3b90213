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
