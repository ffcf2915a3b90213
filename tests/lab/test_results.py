"""The command recorded with a measurement (kimono_lab.results.command)."""
from kimono_lab import results


def test_the_output_options_are_left_out_with_their_values_either_way_they_are_given():
    argv = ["--out", "bench/x.json", "--big", "--plot=docs/p.png", "--cloth-frames", "0", "--cache", "out/c"]
    assert results.command("bench.py", argv, drop=("--out", "--plot", "--cache")) == \
        "python scripts/bench.py --big --cloth-frames 0"
    assert results.command("bench.py", ["--outline", "1"], drop=("--out",)) == "python scripts/bench.py --outline 1"
