"""Every port a campaign's cluster opens is on loopback: the embedded LocalCluster's (its scheduler's HTTP server
on a free port of 127.0.0.1, no warning when something else holds 8787), and those of the external-cluster
recipe in README.md (``dask scheduler`` + ``dask worker``, run here as written but for free ports, stopped by
process id). Sockets read with psutil, for this process and every process it started."""

from __future__ import annotations

import os
import re
import shlex
import socket
import subprocess
import sys
import time
import warnings
from pathlib import Path

import psutil
import pytest

from servers import assert_port_closes, stop_process_group
from wmr_mj.campaign.executor import DaskRunner

REPO = Path(__file__).resolve().parents[2]
LOOPBACK = {"127.0.0.1", "::1"}


def _listening(pids) -> list[tuple[int, str, int]]:
    """``(pid, address, port)`` of every listening TCP socket of the processes ``pids``."""
    out = []
    for pid in pids:
        try:
            conns = psutil.Process(pid).net_connections(kind="tcp")
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
        out += [(pid, c.laddr.ip, c.laddr.port) for c in conns if c.status == psutil.CONN_LISTEN]
    return out


def _tree(pid: int) -> list[int]:
    p = psutil.Process(pid)
    return [pid] + [c.pid for c in p.children(recursive=True)]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_the_embedded_cluster_listens_on_loopback_only_and_says_nothing_when_8787_is_taken():
    holder = socket.socket()
    holder.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        holder.bind(("127.0.0.1", 8787))
        holder.listen(1)
    except OSError:  # something else holds it already: the condition of the test
        holder.close()
        holder = None
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with DaskRunner(None, 2) as runner:
                http = runner.cluster.scheduler.http_server
                socks = [s for s in _listening(_tree(os.getpid())) if holder is None or s[2] != 8787]
        assert [str(w.message) for w in caught] == []
        assert http.address == "127.0.0.1" and http.port not in (8787, 0)
        # the scheduler's comm and HTTP ports here, and in each of the 2 nannies and 2 workers their comm port and
        # the workers' HTTP ports
        assert len(socks) >= 2 + 2 + 2 * 2, socks
        assert {addr for _, addr, _ in socks} <= LOOPBACK, socks
        assert any(port == http.port for _, _, port in socks)
    finally:
        if holder is not None:
            holder.close()


def _recipe() -> list[list[str]]:
    """The ``dask scheduler`` and ``dask worker`` lines of README.md's external-cluster recipe."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    lines = [ln.rstrip(" &") for ln in re.findall(r"^\.venv/bin/dask (?:scheduler|worker) .*$", text, re.M)]
    assert len(lines) == 2 and lines[0].startswith(".venv/bin/dask scheduler")
    return [shlex.split(ln)[1:] for ln in lines]


@pytest.mark.slow
def test_the_readme_cluster_recipe_listens_on_loopback_only(tmp_path):
    port, http = _free_port(), _free_port()
    sched, work = _recipe()
    sub = {"8786": str(port), "127.0.0.1:8786": f"127.0.0.1:{port}", "tcp://127.0.0.1:8786": f"tcp://127.0.0.1:{port}",
           "127.0.0.1:8787": f"127.0.0.1:{http}"}
    sched, work = ([sub.get(a, a) for a in cmd] for cmd in (sched, work))
    assert "--dashboard-address" in sched and "--host" in work and "--dashboard-address" in work
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])])}
    log = open(tmp_path / "dask.log", "w")
    procs = [subprocess.Popen([sys.executable, "-m", "dask", *cmd], stdout=log, stderr=log, env=env,
                              start_new_session=True) for cmd in (sched, work)]
    try:
        from distributed import Client

        deadline = time.time() + 90
        while True:
            try:
                with Client(f"tcp://127.0.0.1:{port}", timeout="5s") as c:
                    c.wait_for_workers(2, timeout=60)
                break
            except (OSError, TimeoutError):
                if time.time() > deadline:
                    raise
                time.sleep(0.5)
        pids = [q for p in procs for q in _tree(p.pid)]
        socks = _listening(pids)
        assert {p for p, _, _ in socks} and (procs[0].pid, "127.0.0.1", http) in socks, socks
        # scheduler: comm + HTTP; per worker (2): nanny comm, worker comm, worker HTTP
        assert len(socks) >= 2 + 2 * 3, socks
        assert {addr for _, addr, _ in socks} <= LOOPBACK, socks
    finally:
        for p in reversed(procs):
            stop_process_group(p)
        log.close()
    assert_port_closes(port, "dask scheduler")
    assert_port_closes(http, "dask scheduler's HTTP server")
