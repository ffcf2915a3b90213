"""Ctrl-C for the long commands, noticed where a command can stop.

A KeyboardInterrupt raised while Blender runs Python for itself (a frame or depsgraph handler,
an importer, a render callback) is printed and swallowed by Blender, and the run goes on; and
during a frame most of the time is spent there. So while a command runs (``watch``), Ctrl-C
(SIGINT) only notes that it was pressed, and the long loops call ``check`` after each frame, in
their own code outside any handler, which raises ``Interrupted`` there. What was under way is
dropped by the usual clean-up (``scene.written_whole`` removes its partial file); what was
finished before is kept.

``Interrupted`` is a KeyboardInterrupt: an ``except Exception`` lets it through, and whatever
catches Ctrl-C catches it. Outside a ``watch`` (the tab's operators) nothing is noted, so
``check`` does nothing there.
"""
import signal
import sys
import threading
from contextlib import contextmanager


class Interrupted(KeyboardInterrupt):
    """Ctrl-C, raised where the command can stop: between frames."""


_pressed = []  # presses not yet raised as Interrupted
_depth = [0]  # watches entered: the outermost sets the handler and puts the previous one back
NOTICE = "stopping after this frame (Ctrl-C)"


def _note(number, frame):
    first = not _pressed
    _pressed.append(number)
    if first:  # a frame can take long: say that the press was seen
        try:
            # On a terminal a progress line may be open: the notice goes on a line of its own.
            sys.stderr.write(("\n" if sys.stderr.isatty() else "") + NOTICE + "\n")
            sys.stderr.flush()
        except (RuntimeError, OSError, ValueError):
            pass  # pressed in the middle of a write to stderr (a reentrant call): the stop matters, not the line


@contextmanager
def watch():
    """While the block runs, Ctrl-C is noted for ``check`` rather than raised; pressed and not yet
    raised when the block ends, it is raised then. Nests (only the outermost sets the handler)
    and puts the previous handler back however the block ends. Outside the main thread, where
    Python sets no signal handler, nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    outermost, stopped = _depth[0] == 0, False
    if outermost:
        _pressed.clear()
        previous = signal.signal(signal.SIGINT, _note)
    _depth[0] += 1
    try:
        yield
    finally:
        _depth[0] -= 1
        if outermost:
            # None: a handler Python did not set (a Blender binary's own), which Python cannot
            # put back; the default then ends the process on Ctrl-C.
            signal.signal(signal.SIGINT, signal.SIG_DFL if previous is None else previous)
            stopped = bool(_pressed)
            _pressed.clear()  # also when an error ends the block: nothing is left for a later watch
    if stopped:
        raise Interrupted()
    check()  # an inner watch: a press not raised yet is raised where its block ends


def check():
    """Raise ``Interrupted`` if Ctrl-C was pressed in a ``watch`` and not raised yet. Call it where
    stopping leaves nothing half done: after a frame, outside Blender's handlers."""
    if _pressed:
        _pressed.clear()
        raise Interrupted()
