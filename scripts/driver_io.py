"""Shared by the drivers (plan.py, storm_worker.py): their stdout carries JSON only."""

import os
import sys


def protect_stdout():
    """Keep a private handle on the real stdout and point fd 1 at stderr.

    Child processes (java) and native libraries (Storm's log) writing to fd 1 then end up on stderr,
    so the driver's JSON is the only thing on stdout.
    """
    sys.stdout.flush()
    real_fd = os.dup(1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    return os.fdopen(real_fd, "w", encoding="utf-8")


def _kill_tree():
    """SIGKILL every other process that carries this driver's tree token (orchestrate's process.rs):
    ENHSP's JVM runs in a session of its own, so only its environment ties it to us."""
    import signal

    token = os.environ.get("ORCHESTRATE_TREE")
    if not token:
        return
    needle = ("ORCHESTRATE_TREE=" + token + "\0").encode()
    me = os.getpid()
    for name in os.listdir("/proc"):
        if not name.isdigit() or int(name) == me:
            continue
        try:
            with open(f"/proc/{name}/environ", "rb") as f:
                if needle in f.read():
                    os.kill(int(name), signal.SIGKILL)
        except OSError:
            pass


def end_tree_with_parent(folders=(), lines=None):
    """End this driver's whole tree when orchestrate goes (its end of our stdin closes, however it died),
    and remove `folders` (the drivers' own and the tree's TMPDIR, which orchestrate can no longer
    remove). With a queue as `lines`, the lines read on the way (a worker's requests) are put on it."""
    import shutil
    import threading

    import time

    parent = os.getppid()

    def watch():
        pending = b""
        try:
            while True:
                chunk = os.read(0, 65536)
                if not chunk:
                    break
                if lines is not None:
                    pending += chunk
                    *whole, pending = pending.split(b"\n")
                    for line in whole:
                        lines.put(line.decode("utf-8", "replace"))
        except OSError:
            pass
        _kill_tree()
        # The folder goes only if orchestrate is gone (we were handed to another parent); a live
        # orchestrate that closed our stdin still needs it, and removes it itself at exit.
        for _ in range(50):
            if os.getppid() != parent:
                for folder in folders:
                    shutil.rmtree(folder, ignore_errors=True)
                break
            time.sleep(0.02)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()
