"""``wmr-mj view PATH [--web]``: open a run's ``run.rrd`` or a campaign's ``campaign.rrd`` in the Rerun viewer.

Without ``--web`` the native viewer of the installed rerun-sdk opens the file (its recording server on
127.0.0.1 only); on a machine without a display (no ``DISPLAY``, ``WAYLAND_DISPLAY`` or ``WAYLAND_SOCKET``)
the command says to use ``--web`` instead (exit code 2), and a viewer that fails is one line (exit 1).
With ``--web`` (a headless machine, e.g. a cluster node) the rerun-sdk's own server loads the recording and serves
Rerun's web viewer on ``localhost`` (HTTP on ``--port``, the recording over gRPC on ``--grpc-port``);
the command prints the URL to open, and the ``ssh -L`` forwarding of both ports for a remote machine,
and serves until Ctrl-C. ``--json`` prints ``{"url", "rrd", "port", "grpc_port"}`` once serving (without
``--web``: ``{"rrd", "viewer", "exit_code"}`` when the native viewer closes).
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.parse
from pathlib import Path

from wmr_mj.errors import ConfigError

__all__ = ["cmd_view", "resolve_recording", "web_url", "has_display"]


def resolve_recording(path: str | Path) -> Path:
    """The ``.rrd`` file that ``path`` names: a file, or a folder holding ``campaign.rrd`` or ``run.rrd``."""
    p = Path(path)
    if p.is_dir():
        for name in ("campaign.rrd", "run.rrd"):
            if (p / name).is_file():
                return p / name
        raise ConfigError(f"PATH: {p} holds neither campaign.rrd nor run.rrd (write one with 'wmr-mj sweep-report' "
                          f"or 'wmr-mj run --out DIR')")
    if not p.is_file():
        raise ConfigError(f"PATH: no such file or folder: {p}")
    if p.suffix != ".rrd":
        raise ConfigError(f"PATH: {p} is not a Rerun recording (.rrd)")
    return p


def web_url(port: int, grpc_port: int) -> str:
    """The web viewer's address with the recording's gRPC stream to connect to."""
    src = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
    return f"http://127.0.0.1:{port}/?url={src}"


def _port(name: str, v: int) -> int:
    if not 1 <= v <= 65535:
        raise ConfigError(f"{name}: must be a port in [1, 65535], got {v}")
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", v))
        except OSError:
            raise ConfigError(f"{name}: port {v} on 127.0.0.1 is in use; choose another") from None
    return v


def _serve(rrd: Path, port: int, grpc_port: int, as_json: bool) -> int:
    cmd = [sys.executable, "-m", "rerun", "--serve-web", "--web-viewer-port", str(port), "--port", str(grpc_port),
           "--bind", "127.0.0.1", str(rrd)]
    # ``python -m rerun`` runs the viewer binary as its child: a session of its own, so that stopping
    # the server stops the whole group (the binary too)
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.time() + 60
    while True:
        if proc.poll() is not None:
            err = " ".join(proc.stderr.read().decode(errors="replace").split())[-400:]
            raise ConfigError(f"--web: the Rerun server stopped ({err})")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5), \
                    socket.create_connection(("127.0.0.1", grpc_port), timeout=0.5):
                break
        except OSError:
            if time.time() > deadline:
                _stop(proc)
                raise ConfigError("--web: the Rerun web viewer did not start within 60 s") from None
            time.sleep(0.2)
    url = web_url(port, grpc_port)
    if as_json:
        print(json.dumps({"url": url, "rrd": str(rrd), "port": port, "grpc_port": grpc_port}), flush=True)
    else:
        print(f"serving {rrd} in Rerun's web viewer: open\n  {url}\non a remote machine forward both ports first: "
              f"ssh -L {port}:127.0.0.1:{port} -L {grpc_port}:127.0.0.1:{grpc_port} HOST\n(Ctrl-C stops)", flush=True)
    prev = signal.getsignal(signal.SIGTERM)
    signal.signal(signal.SIGTERM, lambda *a: (_ for _ in ()).throw(KeyboardInterrupt()))
    try:
        return proc.wait()
    except KeyboardInterrupt:
        return 0
    finally:
        signal.signal(signal.SIGTERM, prev)
        _stop(proc)


def _stop(proc: subprocess.Popen) -> None:
    """Stop the server's process group (the ``python -m rerun`` wrapper and the viewer binary it started)."""
    for sig, wait in ((signal.SIGTERM, 10), (signal.SIGKILL, 5)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def has_display() -> bool:
    """Whether a native window can open: always on macOS and Windows, elsewhere when ``DISPLAY`` (X11),
    ``WAYLAND_DISPLAY`` or ``WAYLAND_SOCKET`` is set (what the viewer's windowing library, winit, needs)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return any(os.environ.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"))


def _open_native(rrd: Path) -> int:
    """The native viewer on ``rrd``; its recording server listens on 127.0.0.1 only. Its log goes to a temporary
    file, of which the last error line is printed (one line) when the viewer fails."""
    import tempfile

    cmd = [sys.executable, "-m", "rerun", "--bind", "127.0.0.1", str(rrd)]
    with tempfile.TemporaryFile() as log:
        rc = subprocess.call(cmd, stderr=log)
        if rc == 0:
            return 0
        log.seek(0)
        lines = [ln.strip() for ln in log.read().decode(errors="replace").splitlines() if ln.strip()]
    last = next((ln for ln in reversed(lines) if "error" in ln.lower()), lines[-1] if lines else f"exit code {rc}")
    last = re.sub(r" at \S+\.rs:\d+", "", last)  # the Rust source location of the error
    print(f"wmr-mj: error: view: the Rerun viewer stopped ({last[-300:]}); on a machine without a display serve "
          f"the web viewer instead: wmr-mj view {rrd} --web", file=sys.stderr)
    return 1


def cmd_view(args) -> int:
    """The ``wmr-mj view`` command."""
    rrd = resolve_recording(args.path)
    if args.web:
        return _serve(rrd, _port("--port", args.port), _port("--grpc-port", args.grpc_port), args.json)
    if not has_display():
        raise ConfigError(f"view: no display to open the Rerun viewer on (DISPLAY, WAYLAND_DISPLAY and WAYLAND_SOCKET "
                          f"are unset); serve the web viewer instead: wmr-mj view {args.path} --web")
    rc = _open_native(rrd)
    if rc == 0 and args.json:
        print(json.dumps({"rrd": str(rrd), "viewer": "native", "exit_code": rc}))
    return rc
