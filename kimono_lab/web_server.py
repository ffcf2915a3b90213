"""The web viewer's own server (``web/serve.mjs``, run with Node.js) for the lab and the browser
test: ``web/`` and any folders mounted under a prefix, on a free port of 127.0.0.1, for as long
as the ``with`` block lasts::

    with web_server.serve({"data": folder}) as url:   # http://127.0.0.1:PORT/
        ...  # url + "index.html?file=/data/kimono.glb"
"""
import contextlib
import os
import re
import select
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SERVE = os.path.join(ROOT, "web", "serve.mjs")


@contextlib.contextmanager
def serve(mounts=None, node="node", timeout=30.0):
    """Yields the server's base URL; the server is stopped when the block ends. ``mounts`` maps a
    prefix to a folder (served at ``/PREFIX/``)."""
    command = [node, SERVE, "--port", "0", "--quiet"]
    for prefix, folder in (mounts or {}).items():
        command += ["--mount", f"{prefix}={os.fspath(folder)}"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    try:
        # The first line says where it listens, once it does; a server that fails ends instead.
        ready, _, _ = select.select([process.stdout], [], [], timeout)
        line = process.stdout.readline() if ready else ""
        found = re.search(r"http://127\.0\.0\.1:\d+/", line)
        if not found:
            raise RuntimeError(f"web/serve.mjs did not start within {timeout:g} s: {line.strip() or 'no output'}")
        yield found.group(0)
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        process.stdout.close()
