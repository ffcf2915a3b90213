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


def blender_report(error):
    """The one line a person needs from Blender's ``RuntimeError`` of an operator's report: the
    message, without the "Error: " prefix, the "Location:" line or a Python traceback's frames
    (of a traceback, its last line: the exception)."""
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    lines = [line for line in lines if not line.startswith("Location:")]
    if not lines:
        return "Blender reported an error with no message"
    first = lines[0].removeprefix("Error:").strip()
    if first.startswith("Python: Traceback"):
        return lines[-1]
    return first


def is_blender_report(error):
    """Whether ``error`` is an operator's report (Blender raises those as ``RuntimeError`` whose
    text starts "Error:"), not a fault of the add-on's own code."""
    return isinstance(error, RuntimeError) and str(error).lstrip().startswith("Error:")


def os_error_line(error):
    """An ``OSError`` as one line: what failed, on which file."""
    where = f"{error.filename}: " if getattr(error, "filename", None) else ""
    return f"{where}{error.strerror or error}"
