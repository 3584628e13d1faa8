"""Test helpers for servers a test starts on 127.0.0.1 (Rerun viewers): stop one by its process id, with
the children it started, and check that its port closed."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time


def assert_port_closes(port: int, what: str, timeout_s: float = 15.0) -> None:
    """Fail unless nothing listens on ``127.0.0.1:port`` within ``timeout_s`` seconds."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
        except OSError:
            return
        time.sleep(0.2)
    raise AssertionError(f"{what} still listens on port {port} after it was stopped")


def stop_process_group(proc: subprocess.Popen, wait_s: float = 15.0) -> None:
    """SIGTERM, then SIGKILL, to the process group of ``proc`` (started with ``start_new_session=True``)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait_s)
            return
        except subprocess.TimeoutExpired:
            continue
