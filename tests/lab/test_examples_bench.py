"""The examples bench's variants of a preset: changed for one measurement, then put back."""
import pytest

from kimono_addon.blender.examples import cloth
from kimono_lab import examples_bench


def test_a_variant_changes_the_preset_and_the_silk_only_while_it_is_measured():
    preset, damping = cloth.QUALITY["final"], cloth.CLOTH["air_damping"]
    with examples_bench.varied("final", "substeps=6+air_damping=20+settle_mm=0.5"):
        changed = cloth.QUALITY["final"]
        assert (changed.substeps, changed.settle_mm, cloth.CLOTH["air_damping"]) == (6, 0.5, 20.0)
        assert isinstance(changed.substeps, int) and changed.hold_frames == preset.hold_frames
        assert preset.substeps == 10  # the preset itself is not edited, a copy stands in
    assert cloth.QUALITY["final"] is preset and cloth.CLOTH["air_damping"] == damping
    with examples_bench.varied("final", "default"):
        assert cloth.QUALITY["final"].__dict__ == preset.__dict__


def test_a_variant_naming_no_setting_is_refused_and_changes_nothing():
    with pytest.raises(SystemExit, match="no preset or silk setting 'stiffness'"):
        with examples_bench.varied("draft", "substeps=3+air_damping=1+stiffness=2"):
            pass
    assert cloth.QUALITY["draft"].substeps == 5 and cloth.CLOTH["air_damping"] == 5.0
