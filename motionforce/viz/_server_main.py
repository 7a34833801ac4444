"""The meshcat server child process started by :class:`motionforce.viz.MeshcatServer`.

Run as ``python -m motionforce.viz._server_main --info-file PATH [--host H] [--port P]``.
It runs meshcat's own ``ZMQWebSocketBridge`` (the viewer files shipped with meshcat, no
download), with two differences from ``python -m meshcat.servers.zmqserver``:

* the web server (HTTP + websocket) listens on ``--host`` only (default ``127.0.0.1``);
  meshcat 0.3.2 calls tornado's ``listen(port)`` without an address, i.e. on every
  interface. The ZeroMQ command socket always binds to ``127.0.0.1``: whoever can reach it
  can draw anything, so it is never exposed;
* the URLs are written, as JSON, to ``--info-file`` (atomically, by rename) instead of being
  printed on a pipe, so the parent can send the child's output to a file or to
  ``/dev/null``: an unread pipe freezes the server once its buffer is full.

The process exits by itself within about a second when ``--parent-pid`` is given and that
process is gone, so a parent killed with ``SIGKILL`` leaves no server holding its ports.
On its way out (parent gone, ``SIGTERM``, ``SIGINT``) it removes ``--remove-dir`` (the
temporary folder of its info file), so no ``motionforce-meshcat-*`` folder is left behind.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import sys
from collections.abc import Sequence
from typing import Any

LOOPBACK = "127.0.0.1"
DEFAULT_WEB_PORT = 7000


def _parse(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m motionforce.viz._server_main",
        description="meshcat server bound to one address (motionforce).",
    )
    parser.add_argument("--info-file", required=True, help="where to write the URLs (JSON)")
    parser.add_argument("--host", default=LOOPBACK, help="address of the web server")
    parser.add_argument(
        "--port", type=int, default=None, help="web port (default: first free from 7000)"
    )
    parser.add_argument("--parent-pid", type=int, default=None, help="exit when it is gone")
    parser.add_argument("--remove-dir", default=None, help="folder to remove on exit")
    return parser.parse_args(argv)


def _display_host(host: str) -> str:
    """The host written in ``web_url``: the loopback address for wildcard binds."""
    return LOOPBACK if host in ("", "0.0.0.0", "::") else host


def main(argv: Sequence[str] | None = None) -> int:
    """Start the bridge, write the info file, serve until terminated."""
    args = _parse(argv)
    try:
        return _serve(args)
    finally:
        if args.remove_dir:
            shutil.rmtree(args.remove_dir, ignore_errors=True)


def _serve(args: argparse.Namespace) -> int:
    import tornado.ioloop
    from meshcat.servers import zmqserver

    web_host = str(args.host)

    class _Bridge(zmqserver.ZMQWebSocketBridge):
        def make_app(self) -> Any:
            app = super().make_app()
            listen = app.listen

            def listen_on_host(port: int, address: str = "", **kwargs: Any) -> Any:
                return listen(port, address=web_host, **kwargs)

            app.listen = listen_on_host
            return app

    bridge = _Bridge(host=LOOPBACK, port=args.port)
    port = int(bridge.fileserver_port)
    bridge.web_url = f"http://{_display_host(web_host)}:{port}/static/"
    info = {
        "zmq_url": bridge.zmq_url,
        "web_url": bridge.web_url,
        "host": web_host,
        "port": port,
        "pid": os.getpid(),
    }
    tmp = f"{args.info_file}.tmp"
    with open(tmp, "w") as fh:
        json.dump(info, fh)
    os.replace(tmp, args.info_file)

    if args.parent_pid is not None:
        parent = int(args.parent_pid)

        def watch_parent() -> None:
            if os.getppid() != parent:
                tornado.ioloop.IOLoop.current().stop()

        tornado.ioloop.PeriodicCallback(watch_parent, 500).start()
    # SIGTERM from close() unwinds like Ctrl-C, so main() removes the folder on the way out
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
