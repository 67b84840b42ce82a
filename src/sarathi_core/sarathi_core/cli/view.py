"""``sarathi view [--port P] [--host H]``: the viewer component in this process, against the running system.

A command of the ``sarathi`` CLI (group ``sarathi.cli``, registered by this package). It creates the
viewer (`sarathi_core.viewer.node.Viewer`), configures and activates it, prints its URL and serves
until Ctrl-C (or SIGTERM), then releases it. The page shows what the running system publishes; a
system that starts later is picked up as it comes. A system config may list ``viewer`` instead.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from sarathi_core.cli.extensions import CommandExtension


class ViewCommand(CommandExtension):
    NAME = "view"
    HELP = "serve the 3D viewer (robot, scene, planned path) of the running system; Ctrl-C stops it"

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument(
            "--port", type=int, default=None, help="TCP port (default: the viewer's `port`, 8480; 0 = any free)"
        )
        parser.add_argument(
            "--host",
            default=None,
            help="address to serve on (default 127.0.0.1, this machine only; see docs/viewer.md before another)",
        )

    def run(self, args: argparse.Namespace) -> int:
        import rclpy
        from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
        from rclpy.parameter import Parameter

        from sarathi_core.viewer.node import Viewer

        overrides = []
        if args.port is not None:
            if not 0 <= args.port <= 65535:
                print(f"error: --port {args.port} is not a TCP port", file=sys.stderr)
                print("  hint: give 1..65535, or 0 for any free port", file=sys.stderr)
                return 2
            overrides.append(Parameter("port", value=args.port))
        if args.host is not None:
            overrides.append(Parameter("host", value=args.host))
        rclpy.init()
        stop = threading.Event()
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
        executor = MultiThreadedExecutor(num_threads=4)
        node = None
        try:
            node = Viewer(parameter_overrides=overrides)
            executor.add_node(node)
            spinner = threading.Thread(target=executor.spin, daemon=True)
            spinner.start()
            node.trigger_configure()
            node.trigger_activate()
            url = node.state.values.get("url")
            if not url:
                error = node.state.last_error
                print(f"error: {error.message or 'the viewer did not start'}", file=sys.stderr)
                if error.hint:
                    print(f"  hint: {error.hint}", file=sys.stderr)
                return 1
            print(f"the viewer is at {url} (open it in a browser); Ctrl-C stops it", flush=True)
            while not stop.wait(0.5) and spinner.is_alive():
                pass
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            if node is not None:
                node.release()
                executor.remove_node(node)
                node.destroy_node()
            executor.shutdown(timeout_sec=1.0)
            rclpy.try_shutdown()
        return 0
