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
