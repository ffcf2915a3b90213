"""What the pipeline's steps share: their one error type, the one line a Blender report or an
OS error becomes, and a progress line."""
import sys
import time


class PipelineError(ValueError):
    """Bad input to a pipeline step: one line, shown as it is (exit status 2 on the CLI)."""


class Progress:
    """A long step's progress, with the time left: the one reporter of the command line's steps
    and the tab's long operators. On a terminal: one line on stderr, rewritten in place (at most
    ten times a second) and ended when the step is. Into a file or a pipe (a farm's log): a line
    every ``every`` seconds, and the last. With ``show`` (a modal operator's status bar), each
    line is handed to it instead, at most ten times a second. Call it with the count done."""

    def __init__(self, label, total, stream=None, every=5.0, show=None):
        self.label, self.total, self.every, self.show = label, total, every, show
        self.stream = stream if stream is not None else sys.stderr
        self.start = self.shown = time.perf_counter()
        self.on_terminal = show is not None or bool(getattr(self.stream, "isatty", lambda: False)())
        self.open_line = False

    def __call__(self, done, total=None, note="", label=None, share=None):
        """``done`` of ``total`` (the last total when not given). ``label``: a new part of the
        step begins (the next example of several), shown at once. ``share``: the part of the
        whole step done, when that is not ``done / total`` (the time left is counted from it)."""
        if total is not None:
            self.total = total
        now = time.perf_counter()
        last = done >= self.total
        begins = label is not None and label != self.label
        if begins:
            self.label = label
        if not (last or begins) and now - self.shown < (0.1 if self.on_terminal else self.every):
            return
        self.shown = now
        elapsed = now - self.start
        if share is None:
            left = elapsed / done * (self.total - done) if done else 0.0
        else:
            left = elapsed / share * (1.0 - share) if share > 0 else 0.0
        line = f"{self.label} {done}/{self.total}  {elapsed:6.1f} s  ETA {left:6.1f} s" + (f"  {note}" if note else "")
        if self.show is not None:
            self.show(line)
            return
        if self.on_terminal:
            self.stream.write("\r" + line + "\x1b[K" + ("\n" if last else ""))
            self.open_line = not last
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def end(self):
        """End a line left open on a terminal (a step, or a part of it, stopped before its last
        count)."""
        if self.open_line:
            self.stream.write("\n")
            self.stream.flush()
            self.open_line = False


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
