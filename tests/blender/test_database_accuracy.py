"""kimono_lab.database_accuracy on the sample database: every mode measured at the validation
poses, exact where the answer is known."""
import json
import os

from kimono_lab import database_accuracy

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SAMPLE = os.path.join(REPO, "assets", "kimono", "manifest.json")


def test_every_mode_at_every_validation_pose_and_fitted_exact_at_rest(tmp_path):
    out = tmp_path / "accuracy.json"
    assert database_accuracy.main(["--manifest", SAMPLE, "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    (db,) = result["databases"]
    assert db["manifest"] == "assets/kimono/manifest.json" and db["targets"] == 18
    ways = {"skinning", "nearest", "nearest_swing_twist"} | {m + s for m in database_accuracy.MODES for s in ("", "_swing_twist")}
    for set_name in ("t_pose", "validation"):
        assert set(db["summary"][set_name]) == ways
    poses = json.load(open(os.path.join(REPO, "assets", "kimono", "validation.json")))["poses"]
    assert [r["pose"] for r in db["per_pose"] if r["set"] == "validation"] == [p["name"] for p in poses]
    rest = db["summary"]["t_pose"]
    # At rest the truth is the base mesh: no key (skinning) and mode fitted (rest is one of its
    # examples) give it back; paper falls back to the nearest example and does not.
    assert rest["skinning"]["sleeves"]["max"] < 0.05 and rest["fitted"]["sleeves"]["max"] < 0.05
    assert rest["paper"]["sleeves"]["mean"] > 1.0
    # Away from rest the examples do better than skinning.
    assert db["summary"]["validation"]["paper"]["sleeves"]["mean"] < db["summary"]["validation"]["skinning"]["sleeves"]["mean"]


def test_a_missing_manifest_is_one_line_and_exit_2(tmp_path, capsys):
    assert database_accuracy.main(["--manifest", str(tmp_path / "none.json"), "--out", str(tmp_path / "a.json")]) == 2
    assert "no manifest" in capsys.readouterr().err and not (tmp_path / "a.json").exists()
