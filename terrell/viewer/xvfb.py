"""A virtual X server (Debian's Xvfb) for running the viewer without a screen: tests,
benchmarks, screenshots on a headless machine."""

from __future__ import annotations

import os
import shutil
import subprocess

from ..errors import TerrellError

__all__ = ["start_xvfb"]


def start_xvfb(screen: str = "1280x720x24") -> tuple[subprocess.Popen, str]:
    """Start Xvfb on a display number it picks itself (``-displayfd``).

    Returns
    -------
    (Popen, str)
        The server's process (terminate it when done) and its ``DISPLAY`` value, e.g. ``":1"``.

    Raises
    ------
    TerrellError
        If Xvfb is not installed (``./run.sh`` installs it) or does not start.
    """
    binary = shutil.which("Xvfb")
    if binary is None:
        raise TerrellError("Xvfb is not installed: ./run.sh installs it (Debian package xvfb)")
    read_end, write_end = os.pipe()
    proc = subprocess.Popen(
        [binary, "-displayfd", str(write_end), "-screen", "0", screen, "-nolisten", "tcp"],
        pass_fds=(write_end,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write_end)
    with os.fdopen(read_end) as f:
        number = f.readline().strip()
    if not number:
        raise TerrellError(f"Xvfb did not start (exit status {proc.wait()})")
    return proc, f":{number}"
