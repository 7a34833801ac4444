"""Suite-wide checks."""

from __future__ import annotations

import os

import pytest


def _meshcat_servers() -> list[str]:
    """Meshcat server processes started by this test process (directly or not)."""
    try:
        import psutil
    except ImportError:  # pragma: no cover - psutil is in the test extra
        return []
    found = []
    for child in psutil.Process(os.getpid()).children(recursive=True):
        try:
            cmd = " ".join(child.cmdline())
        except (psutil.NoSuchProcess, psutil.ZombieProcess, psutil.AccessDenied):
            continue
        if "_server_main" in cmd or "meshcat.servers" in cmd:
            found.append(f"pid {child.pid}: {cmd}")
    return found


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Fail the run if any test left a meshcat server running (issue: no orphans)."""
    left = _meshcat_servers()
    if left:
        print("\nmeshcat servers left running after the tests:\n  " + "\n  ".join(left))
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
