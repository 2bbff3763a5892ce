"""One ``main`` for every node: signals, spinning, shutting down, exit codes.

:func:`run` is what each node's entry point calls::

    def main(args: list[str] | None = None) -> int:
        return run("khepera_driver", KheperaDriver, args)

Exit codes: 0 after a clean stop, 2 for a bad parameter (one line on stderr naming it), 1 when
the node cannot start for a system error (a file it cannot open) or when its ``close`` reports
a failure (a policy or a recording that could not be written).
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable
from typing import Any

from gpfrl_ros.parameters import ParameterError

#: Every signal that asks a node to stop: Ctrl-C, ``kill``, a closed terminal or a dropped ssh
#: connection (SIGHUP), Ctrl-\ (SIGQUIT). Each one ends the node the same, clean way.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT)

#: Seconds each spin waits for work before the stop event is checked again.
SPIN_PERIOD = 0.05


def spin_until(node: Any, stop: threading.Event, executor: Any = None) -> None:
    """Serve ``node``'s callbacks one at a time until ``stop`` is set or rclpy shuts down,
    on ``executor`` (which ``node`` is added to already, and which the caller shuts down) or
    on a single-threaded executor of its own."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    own = executor is None
    if own:
        executor = SingleThreadedExecutor()
        executor.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_PERIOD)
    except ExternalShutdownException:
        pass
    finally:
        if own:
            executor.shutdown()


def run(
    name: str,
    factory: Callable[[], Any],
    args: list[str] | None = None,
    *,
    body: Callable[[Any, threading.Event], int | None] | None = None,
) -> int:
    """Build the node with ``factory``, run it until a stop signal, close it; the exit code.

    The signals only set an event that the loop checks between callbacks: rclpy's own handler
    shuts the context down under a running callback, and a busy node then dies with an
    RCLError instead of stopping its wheels, saving its policy or finishing its recording.
    ``body(node, stop)`` replaces the spin loop (a player's own timing); its int result is the
    exit code. After the loop, ``node.close()`` runs if the node has one; a non-zero int from
    it is the exit code.
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    stop = threading.Event()
    previous = {signum: signal.signal(signum, lambda *_: stop.set()) for signum in STOP_SIGNALS}
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    code = 0
    try:
        try:
            node = factory()
        except ParameterError as error:
            print(f"{name}: {error}", file=sys.stderr, flush=True)
            return 2
        except OSError as error:
            print(f"{name}: {error}", file=sys.stderr, flush=True)
            return 1
        try:
            if body is None:
                spin_until(node, stop)
            else:
                code = body(node, stop) or 0
        finally:
            close = getattr(node, "close", None)
            if close is not None:
                closed = close()
                if isinstance(closed, int) and closed != 0 and code == 0:
                    code = closed
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    return code
