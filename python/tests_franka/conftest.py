"""Fixtures of the `hammer serve` end-to-end tests: a server per test, clients in subprocesses.

libfranka always connects to TCP port 1337 of the address it is given (``kCommandPort``; the
address string cannot carry a port), so each test's server binds 127.0.0.1:1337, one test at a
time (the port checked free first). Everything stays on 127.0.0.1. Every
server and client process runs under a timeout and is killed by its pid at the end.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HAMMER = ROOT / "target" / "release" / "hammer"
CLIENTS = Path(__file__).resolve().parent / "clients"
SERVER_LIFETIME_S = 120
HOST = "127.0.0.1"


def free_loopback_address() -> str:
    """127.0.0.1, once its TCP port 1337 can be bound (the previous test's server may still be
    closing; the server's listener sets SO_REUSEADDR, so a closed one's TIME_WAIT does not
    block it). Waits at most 10 s."""
    deadline = time.monotonic() + 10.0
    while True:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                s.bind((HOST, 1337))
                return HOST
            except OSError as e:
                if time.monotonic() > deadline:
                    raise RuntimeError(
                        f"{HOST}:1337 stays in use ({e}): is a hammer serve running?"
                    ) from e
        time.sleep(0.05)


class Server:
    """A `hammer serve` subprocess on 127.0.0.1:1337."""

    def __init__(self, *extra: str) -> None:
        if not HAMMER.exists():
            raise FileNotFoundError(
                f"{HAMMER}: expected the release binary (cargo build --release)"
            )
        self.host = free_loopback_address()
        cmd = [str(HAMMER), "serve", "--bind", self.host, "--port", "1337"]
        cmd += ["--duration", str(SERVER_LIFETIME_S), *extra]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        if "listening on" not in line:
            self.stop()
            raise RuntimeError(f"hammer serve did not start: {line!r} {self.proc.stderr.read()!r}")

    def stop(self) -> str:
        """Stops the server (SIGINT, then kill after 5 s); returns its remaining stdout."""
        if self.proc.poll() is None:
            self.proc.send_signal(2)
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        return self.proc.stdout.read()


@pytest.fixture
def server():
    s = Server("--lockstep")
    yield s
    s.stop()


def run_client(name: str, host: str, *args: str, timeout: float = 90.0) -> dict:
    """Runs clients/NAME.py against HOST in its own process; returns the JSON it prints last."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in [str(ROOT / "python" / "python"), env.get("PYTHONPATH", "")] if p
    )
    out = subprocess.run(
        [sys.executable, str(CLIENTS / f"{name}.py"), host, *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        check=False,
    )
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode != 0 or not lines:
        raise AssertionError(f"{name} failed (exit {out.returncode}):\n{out.stdout}\n{out.stderr}")
    return json.loads(lines[-1])
