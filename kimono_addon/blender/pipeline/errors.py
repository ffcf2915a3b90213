"""What the pipeline's steps share: their one error type and a progress line."""
import sys
import time


class PipelineError(ValueError):
    """Bad input to a pipeline step: one line, shown as it is (exit status 2 on the CLI)."""


class Progress:
    """One line per step with the rate and the time left, to stderr."""

    def __init__(self, label, total):
        self.label, self.total, self.start = label, total, time.perf_counter()

    def __call__(self, done, total=None, note=""):
        elapsed = time.perf_counter() - self.start
        left = elapsed / done * (self.total - done) if done else 0.0
        print(f"{self.label} {done}/{self.total}  {elapsed:6.1f} s  ETA {left:6.1f} s {note}", file=sys.stderr, flush=True)
