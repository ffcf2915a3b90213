"""The progress line of long steps: one updating line on a terminal, a line every few seconds in
a log, and always the last count."""
import io

import pytest

from kimono_addon.blender.pipeline.errors import Progress


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_a_log_gets_the_last_count_and_not_a_line_per_step():
    log = io.StringIO()
    progress = Progress("bake", 500, stream=log, every=3600.0)
    for done in range(1, 501):
        progress(done)
    lines = log.getvalue().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bake 500/500")


def test_a_log_gets_a_line_whenever_the_interval_has_passed():
    log = io.StringIO()
    progress = Progress("bake", 3, stream=log, every=0.0)
    for done in range(1, 4):
        progress(done)
    assert [line.split()[1] for line in log.getvalue().splitlines()] == ["1/3", "2/3", "3/3"]


def test_a_terminal_gets_one_line_rewritten_in_place():
    terminal = _Terminal()
    progress = Progress("render frame", 4, stream=terminal)
    progress.shown -= 1.0  # as if the last update was a second ago
    progress(1)
    progress.shown -= 1.0
    progress(4)
    text = terminal.getvalue()
    assert text.count("\n") == 1 and text.endswith("\n") and text.count("\r") == 2
    assert "ETA" in text and "4/4" in text.rsplit("\r", 1)[1]


def test_a_stopped_step_ends_its_line():
    terminal = _Terminal()
    progress = Progress("evaluate frame", 10, stream=terminal)
    progress.shown -= 1.0
    progress(3)
    progress.end()
    assert terminal.getvalue().endswith("\n") and terminal.getvalue().count("\n") == 1


def test_a_status_bar_is_handed_each_line_and_no_newline():
    shown = []
    progress = Progress("simulate", 2, show=shown.append)
    progress.shown -= 1.0
    progress(1, 10, label="simulate a (1/2) frame", share=0.05)
    progress(2, 10)  # within a tenth of a second of the last: not shown
    progress(10, 10, share=0.5)
    assert [line.split("  ")[0] for line in shown] == ["simulate a (1/2) frame 1/10", "simulate a (1/2) frame 10/10"]
    assert all("\n" not in line and "\r" not in line for line in shown)


def test_a_new_part_is_shown_at_once_and_the_time_left_counts_the_whole_step():
    log = io.StringIO()
    progress = Progress("simulate", 2, stream=log, every=3600.0)
    progress.start -= 1.0  # as if the step began a second ago
    progress(1, 40, label="simulate a (1/2) frame", share=1 / 80)
    progress(2, 40)  # same part, within the interval: not shown
    progress(1, 40, label="simulate b (2/2) frame", share=41 / 80)
    lines = log.getvalue().splitlines()
    assert [line.split("  ")[0] for line in lines] == ["simulate a (1/2) frame 1/40", "simulate b (2/2) frame 1/40"]
    elapsed, left = (float(lines[0].split()[i]) for i in (5, 8))
    assert left == pytest.approx(elapsed * 79, rel=0.01)  # 1/80 of the whole done, not 1/40 of the part
