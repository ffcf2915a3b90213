"""The JavaScript runtime's fixtures are what the Python core computes now (regenerate them
with ``python -m kimono_lab.web_fixtures`` when the core changes on purpose)."""
import json

import numpy as np

from kimono_lab import web_fixtures


def test_committed_fixtures_are_current():
    committed = json.load(open(web_fixtures.OUT))["cases"]
    fresh = web_fixtures.cases()
    assert len(committed) == len(fresh) == 12
    for old, new in zip(committed, fresh):
        assert old["schema"] == json.loads(json.dumps(new["schema"]))
        for a, b in zip(old["frames"], new["frames"], strict=True):
            np.testing.assert_allclose(a["ratios"], b["ratios"], rtol=0, atol=1e-12)
            np.testing.assert_allclose(a["distances"], b["distances"], rtol=0, atol=1e-12)
