"""A meshcat server owned by motionforce: loopback by default, stopped cleanly.

:class:`MeshcatServer` starts ``python -m motionforce.viz._server_main`` as a child process
and stops it in :meth:`MeshcatServer.close`, at the end of a ``with`` block, when the object
is garbage-collected, and at interpreter exit (:func:`close_all_servers` is registered with
:mod:`atexit`). Differences from ``meshcat.Visualizer()``, which starts its own server
(facts measured with meshcat 0.3.2):

* the web page is served on ``127.0.0.1`` only, unless ``host=`` says otherwise (meshcat's
  server listens on every interface although its URL says ``127.0.0.1``); the ZeroMQ
  command socket is always on ``127.0.0.1``;
* the child's output goes to ``log_file`` or ``/dev/null``, never to an unread pipe (meshcat's
  server logs every browser connection and freezes when the pipe buffer is full);
* closing works (``Visualizer.close()`` raises ``AttributeError`` in 0.3.2) and the child also
  exits by itself when its parent process dies.

Ports: the web server takes the first free port from 7000 (or ``port=``), the command socket
the first free one from 6000, as meshcat does.

Temporary folder: each server has one (``motionforce-meshcat-*`` in the system's temporary
directory, for its info file). It is removed on every exit path: by :meth:`close` (also on
an exception in a ``with`` block, at garbage collection and at exit), and by the server
process itself when it stops because its parent died (even by ``SIGKILL``). If both
processes were killed at once, the folder is stale: the next :class:`MeshcatServer` removes
every ``motionforce-meshcat-*`` folder whose owner processes are all dead (each folder
records them in ``owner.json``).
"""

from __future__ import annotations

import atexit
import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import weakref
from pathlib import Path
from types import TracebackType
from typing import Any

from ..errors import MeshcatServerError, VisualizationError

__all__ = [
    "MeshcatServer",
    "MeshcatServerError",
    "VisualizationError",
    "close_all_servers",
    "remove_stale_folders",
]

LOOPBACK = "127.0.0.1"
TMP_PREFIX = "motionforce-meshcat-"
OWNER_FILE = "owner.json"

_LIVE: weakref.WeakSet[MeshcatServer] = weakref.WeakSet()


def _alive(pid: int) -> bool:
    """True when process ``pid`` exists (a zombie counts as dead)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process: alive
        return True
    try:  # a zombie (exited, not yet reaped) is dead for our purpose
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[-1].split()[0] != "Z"
    except OSError:
        return True


def remove_stale_folders(tmp_root: str | os.PathLike[str] | None = None) -> list[str]:
    """Remove the ``motionforce-meshcat-*`` folders whose owner processes (the parent and
    the server recorded in ``owner.json``) are all dead; return the removed paths.

    Called by every new :class:`MeshcatServer`; folders without ``owner.json`` (still being
    created, or from another tool) are left alone unless older than one hour.
    """
    root = Path(tmp_root if tmp_root is not None else tempfile.gettempdir())
    removed: list[str] = []
    for folder in root.glob(TMP_PREFIX + "*"):
        if not folder.is_dir():
            continue
        try:
            with open(folder / OWNER_FILE) as fh:
                owner = json.load(fh)
            pids = [int(owner.get("parent", 0)), int(owner.get("server", 0))]
            if folder.stat().st_uid != os.getuid():
                continue
        except (OSError, ValueError, TypeError, AttributeError):
            try:
                old = time.time() - folder.stat().st_mtime > 3600.0
            except OSError:
                continue
            if not old or folder.stat().st_uid != os.getuid():
                continue
            pids = []
        if not any(_alive(p) for p in pids):
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(str(folder))
    return removed


def _write_owner(tmpdir: str, server_pid: int) -> None:
    tmp = Path(tmpdir) / (OWNER_FILE + ".tmp")
    with open(tmp, "w") as fh:
        json.dump({"parent": os.getpid(), "server": int(server_pid)}, fh)
    os.replace(tmp, Path(tmpdir) / OWNER_FILE)


def _stop_process(proc: subprocess.Popen[bytes], tmpdir: str, timeout: float = 5.0) -> None:
    """Terminate ``proc`` (SIGTERM, then SIGKILL after ``timeout`` s) and remove ``tmpdir``."""
    try:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout)
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)


class MeshcatServer:
    """A meshcat server in a child process, bound to ``host`` (default loopback only).

    Use it as a context manager, or call :meth:`close`::

        with MeshcatServer() as server:
            vis = server.visualizer()        # a meshcat.Visualizer connected to it
            print(server.web_url)            # http://127.0.0.1:7000/static/

    Args:
        host: the address the web page and its websocket listen on. ``"127.0.0.1"``
            (default) keeps the view on this machine; pass ``"0.0.0.0"`` to expose it
            DELIBERATELY to every network this machine is on (anyone who reaches the port
            sees the scene). The command socket stays on ``127.0.0.1`` either way.
        port: the web port; default: the first free port from 7000.
        log_file: where the child's stdout/stderr go (a path, appended to); default
            ``/dev/null``.
        start_timeout: seconds to wait for the server to report its URLs.
        command_timeout: seconds a client (:meth:`visualizer`) waits for each reply before
            raising ``zmq.Again`` (meshcat itself would wait forever if the server died).

    Raises:
        MeshcatServerError: the child exited early (e.g. ``port`` in use) or did not start
            within ``start_timeout``; the message includes the end of ``log_file``.
    """

    def __init__(
        self,
        host: str = LOOPBACK,
        port: int | None = None,
        *,
        log_file: str | os.PathLike[str] | None = None,
        start_timeout: float = 30.0,
        command_timeout: float = 60.0,
    ) -> None:
        self._host = str(host)
        self._command_timeout_ms = int(1000 * float(command_timeout))
        remove_stale_folders()
        self._tmpdir = tempfile.mkdtemp(prefix=TMP_PREFIX)
        _write_owner(self._tmpdir, 0)
        info_path = Path(self._tmpdir) / "server.json"
        cmd = [
            sys.executable,
            "-m",
            "motionforce.viz._server_main",
            "--info-file",
            str(info_path),
            "--host",
            self._host,
            "--parent-pid",
            str(os.getpid()),
            "--remove-dir",
            self._tmpdir,
        ]
        if port is not None:
            cmd += ["--port", str(int(port))]
        self._log_file = None if log_file is None else Path(log_file)
        try:
            with contextlib.ExitStack() as stack:
                out: Any = subprocess.DEVNULL
                if self._log_file is not None:
                    out = stack.enter_context(open(self._log_file, "ab"))
                # start_new_session: a Ctrl-C / kernel interrupt in the parent does not kill
                # it; the child watches its parent and close() / atexit stop it.
                self._proc: subprocess.Popen[bytes] = subprocess.Popen(
                    cmd,
                    stdin=subprocess.DEVNULL,
                    stdout=out,
                    stderr=subprocess.STDOUT if out is not subprocess.DEVNULL else out,
                    start_new_session=True,
                )
        except BaseException:  # e.g. an unwritable log_file: no process, no folder left
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            raise
        _write_owner(self._tmpdir, self._proc.pid)
        self._finalizer = weakref.finalize(self, _stop_process, self._proc, self._tmpdir)
        _LIVE.add(self)
        try:
            self._info = self._wait_for_info(info_path, float(start_timeout))
        except BaseException:
            self.close()
            raise
        self._visualizers: list[Any] = []

    def _wait_for_info(self, path: Path, timeout: float) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if path.exists():
                with open(path) as fh:
                    info: dict[str, Any] = json.load(fh)
                return info
            if self._proc.poll() is not None:
                raise MeshcatServerError(
                    f"the meshcat server exited with code {self._proc.returncode} before "
                    f"reporting its URL (host {self._host!r}).{self._log_tail()}"
                )
            time.sleep(0.02)
        raise MeshcatServerError(
            f"the meshcat server did not start within {timeout} s.{self._log_tail()} "
            "Pass a larger start_timeout on a slow machine."
        )

    def _log_tail(self) -> str:
        if self._log_file is None:
            return " Pass log_file=... to see its output."
        try:
            tail = self._log_file.read_text(errors="replace")[-2000:]
        except OSError:
            return ""
        return f" Its log ({self._log_file}) ends with:\n{tail}"

    # ------------------------------------------------------------------ properties
    @property
    def host(self) -> str:
        """The address the web server listens on."""
        return self._host

    @property
    def port(self) -> int:
        """The web port (HTTP page and websocket)."""
        return int(self._info["port"])

    @property
    def web_url(self) -> str:
        """URL of the viewer page, e.g. ``http://127.0.0.1:7000/static/``."""
        return str(self._info["web_url"])

    @property
    def zmq_url(self) -> str:
        """URL of the ZeroMQ command socket, e.g. ``tcp://127.0.0.1:6000``."""
        return str(self._info["zmq_url"])

    @property
    def tmpdir(self) -> str:
        """The server's temporary folder (removed when the server stops)."""
        return self._tmpdir

    @property
    def pid(self) -> int:
        """Process id of the server."""
        return int(self._proc.pid)

    @property
    def running(self) -> bool:
        """True until the server process has exited."""
        return self._proc.poll() is None

    # ------------------------------------------------------------------ clients
    def visualizer(self) -> Any:
        """A new ``meshcat.Visualizer`` connected to this server (its banner is silenced).

        The visualizer keeps a reference to this server, so ``MeshcatServer().visualizer()``
        stays usable; the server still stops on :meth:`close` or at exit.

        Raises:
            MeshcatServerError: the server is closed.
        """
        if not self.running:
            raise MeshcatServerError(
                "this MeshcatServer is closed; start a new one with MeshcatServer()."
            )
        import meshcat
        import zmq

        with contextlib.redirect_stdout(io.StringIO()):
            vis = meshcat.Visualizer(zmq_url=self.zmq_url)
        sock = vis.window.zmq_socket
        sock.setsockopt(zmq.RCVTIMEO, self._command_timeout_ms)
        sock.setsockopt(zmq.SNDTIMEO, self._command_timeout_ms)
        sock.setsockopt(zmq.LINGER, 0)
        vis.window.motionforce_server = self  # keeps this server alive while vis is used
        self._visualizers.append(weakref.ref(vis.window))
        return vis

    def close(self) -> None:
        """Stop the server process (idempotent) and close the clients' sockets."""
        for ref in getattr(self, "_visualizers", []):
            window = ref()
            sock = getattr(window, "zmq_socket", None)
            if sock is not None:
                sock.close(linger=0)
        self._visualizers = []
        self._finalizer()
        _LIVE.discard(self)

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "running" if self.running else "closed"
        url = self._info["web_url"] if hasattr(self, "_info") else "?"
        return f"MeshcatServer({url!r}, host={self._host!r}, pid={self._proc.pid}, {state})"


def close_all_servers() -> None:
    """Close every :class:`MeshcatServer` of this process (registered with :mod:`atexit`)."""
    for server in list(_LIVE):
        server.close()


atexit.register(close_all_servers)
