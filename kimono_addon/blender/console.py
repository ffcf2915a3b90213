"""Blender's own chatter kept off a command's output: what Blender and its bundled add-ons print
("Info: Saved copy as ...", an importer's notes, a exporter's missing optional libraries) goes
to a log, and what the add-on prints goes to the user as before. Blender's errors still reach
the user, one line each, when the command ends (when it fails, its own line says why).

Two kinds of output are caught: Blender's C code writes to the process's file descriptors 1 and
2, which are pointed at the log for the command's run; Python code writes to ``sys.stdout`` and
``sys.stderr``, which become streams that pass on what the add-on's own modules write and log
the rest (told apart by the module that called ``write``)."""
import os
import sys
import tempfile
from contextlib import contextmanager

_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # kimono_addon/
_REPORTS = ("Info: ", "Warning: ", "Error: ", "Operator Info: ")


class _Sorting:
    """A text stream that writes what the add-on's own code writes to ``real``, the rest to ``log``."""

    def __init__(self, real, log):
        self._real, self._log = real, log
        self._line_to = None  # where the line being written goes, until its newline

    def write(self, text):
        target = self._line_to
        if target is None:
            caller = sys._getframe(1).f_code.co_filename
            ours = os.path.abspath(caller).startswith(_PACKAGE)
            # An operator's reports are written from C as if by the code that called the
            # operator: they are Blender's, whoever called.
            target = self._real if ours and not text.startswith(_REPORTS) else self._log
        self._line_to = None if text.endswith("\n") else target
        return target.write(text)

    def flush(self):
        self._real.flush()
        self._log.flush()

    def __getattr__(self, name):  # isatty, fileno, encoding...: the real stream's
        return getattr(self._real, name)


def _flush_c_streams():
    # Blender's C code prints through C's buffered stdio: flush it while the log is in place, or
    # the text comes out after the descriptors are put back.
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # no C library to reach (Windows): best effort
        pass


def _is_error(line):
    # Blender's reports print as "Error: ...", its Python exporters' logs as "ERROR ...".
    return line.startswith(("Error:", "ERROR:")) and "Traceback" not in line


@contextmanager
def quiet(enabled=True):
    """Inside the block Blender's chatter goes to a log (nothing changes when not ``enabled``)."""
    if not enabled:
        yield
        return
    sys.stdout.flush()
    sys.stderr.flush()
    _flush_c_streams()
    log = tempfile.TemporaryFile(mode="w+", encoding="utf-8", errors="replace")
    saved = os.dup(1), os.dup(2)
    real_out = os.fdopen(os.dup(saved[0]), "w", buffering=1, encoding=sys.stdout.encoding, errors="replace")
    real_err = os.fdopen(os.dup(saved[1]), "w", buffering=1, encoding=sys.stderr.encoding, errors="replace")
    streams = sys.stdout, sys.stderr
    os.dup2(log.fileno(), 1)
    os.dup2(log.fileno(), 2)
    sys.stdout, sys.stderr = _Sorting(real_out, log), _Sorting(real_err, log)
    failed = True
    try:
        yield
        failed = False
    finally:
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        _flush_c_streams()
        sys.stdout, sys.stderr = streams
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)
        real_out.close()
        real_err.close()
        log.seek(0)
        # A command that fails says why in its own one line, Blender's report included.
        errors = [] if failed else [" ".join(line.split()) for line in log if _is_error(line.strip())]
        log.close()
        for line in dict.fromkeys(errors):  # each once, in order
            print(f"blender: {line}", file=sys.stderr)
        sys.stderr.flush()
