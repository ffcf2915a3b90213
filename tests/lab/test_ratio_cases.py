"""The one table of ratio cases (tests/ratio_cases.json) is what the Python core's reference
computes now (regenerate it with ``python -m kimono_lab.ratio_cases`` when the core changes on
purpose), and its rows are databases in the glTF extras schema the exporter writes."""
import json

import numpy as np

from kimono_addon.core import gltf_schema
from kimono_lab import ratio_cases


def test_committed_table_is_current():
    committed = ratio_cases.load()
    fresh = json.loads(json.dumps(ratio_cases.rows()))
    assert [r["name"] for r in committed] == [r["name"] for r in fresh]
    for old, new in zip(committed, fresh, strict=True):
        what = f"{new['mode']}/{new['fallback']}/{new['distance']}: {new['name']}"
        for field in ("mode", "fallback", "distance", "joints", "examples", "rotations"):
            assert old[field] == new[field], f"{what}: {field}"
        np.testing.assert_allclose(old["distances"], new["distances"], rtol=0, atol=1e-12, err_msg=what)
        np.testing.assert_allclose(old["ratios"], new["ratios"], rtol=0, atol=1e-12, err_msg=what)


def test_the_file_is_written_deterministically(tmp_path, monkeypatch):
    monkeypatch.setattr(ratio_cases, "OUT", str(tmp_path / "ratio_cases.json"))
    ratio_cases.main()
    first = (tmp_path / "ratio_cases.json").read_bytes()
    ratio_cases.main()
    assert (tmp_path / "ratio_cases.json").read_bytes() == first
    assert json.loads(first)["rows"] == json.loads(json.dumps(ratio_cases.rows()))


def test_rows_are_the_exporters_schema():
    for row in ratio_cases.rows()[::7]:
        database = ratio_cases.database_of(row)
        written = gltf_schema.database_extras(database, {e["name"]: k for k, e in enumerate(row["examples"])})
        schema = ratio_cases.schema_of(row)
        assert written["joints"] == schema["joints"]
        assert {k: v for k, v in written.items() if k not in ("joints", "targets")} == \
            {k: v for k, v in schema.items() if k not in ("joints", "targets")}
        # The exporter writes each example at unit length; the table as given (the runtime normalises).
        for a, b in zip(written["targets"], schema["targets"], strict=True):
            assert {k: a[k] for k in ("name", "joint", "morph")} == {k: b[k] for k in ("name", "joint", "morph")}
            np.testing.assert_allclose(a["rotation"], np.array(b["rotation"]) / np.linalg.norm(b["rotation"]), atol=1e-15)
        read, morphs = gltf_schema.read_database_extras(schema)
        assert morphs == list(range(len(row["examples"])))
        np.testing.assert_allclose(read.evaluate(row["rotations"]).ratios, row["ratios"], rtol=0, atol=1e-12)
