"""Running a node process: the ``main`` of every node of the project.

``run_node(NodeClass)``: ``-h``/``--help`` prints the node module's docstring and exits 0; a
``--params-file`` that does not exist is one line naming it (exit 2); then rclpy.init. A node
that refuses its start-up parameters (ValueError, FileNotFoundError or an rclpy
ParameterException; an error with an ``exit_code`` attribute exits with that code) exits with
code 2 and the reason on stderr; so does one given a parameter it does not declare where that
was meant for it alone (``parameters.check_undeclared``: ``-p``, its own params-file section;
one under ``/**`` is logged as a warning). Otherwise it spins on rclpy's EventsExecutor
(measured here: a 4-process ring cycles in about 0.7 ms against 1 ms with the default executor)
until SIGINT or SIGTERM (taken between two callbacks, ``_stop_on_signals``), external shutdown
or the node's own ``finished`` flag, and exits 0. The EventsExecutor dispatches nothing unless
every spin call has a finite timeout, so it is always spun with one. A node with
``deadline_tickers`` (``deadlines.DeadlineTicker``: the realtime plant with ``realtime_wait:
spin``) makes the loop poll instead (``_spin_ticking``): ``spin_once`` with timeout 0 and the
steady clock, the last ``POLL_CALL_S`` before a deadline on the clock alone. A node's
``on_stop(executor)``, where it has one, runs once the loop has ended, before the node is
destroyed (the bag recorder takes what has arrived and closes its bag there). Command-line
tools take the same signal handling through ``init_tool``.
"""
from __future__ import annotations

import contextlib
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable, Optional, Sequence

import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import get_rmw_implementation_identifier

from .intra_process import IntraProcess, check_middleware, use_participant_profile
from .param_sources import missing_params_file, user_arguments
from .parameters import check_undeclared

STARTUP_REFUSALS = (ValueError, FileNotFoundError, ParameterException)
SPIN_TIMEOUT_S = 0.1
LINGER_S = 0.5
"""After a node finishes by itself: wall seconds to keep spinning so its last messages leave."""
ACK_TIMEOUT_S = 5.0
"""Then at most this long in all for the reliable publishers' readers to acknowledge every sample: a
writer that exits takes its unacknowledged samples with it (a recorder 94 /clock ticks behind
lost them when the plant exited at stop_after)."""


def _stop_on_signals(stop: list) -> None:
    """SIGINT and SIGTERM append to ``stop``: the spin loop ends between two callbacks and the
    nodes are destroyed in order. rclpy's own handler shuts the context down whatever runs, so
    a callback publishing at that moment failed ("publisher's context is invalid", logged
    FATAL with its traceback, seen when a plant was stopped mid-run). A second signal raises
    KeyboardInterrupt at once."""
    def on_signal(signum, frame) -> None:
        if stop:
            raise KeyboardInterrupt
        stop.append(signum)

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)


def init_tool(args: Optional[list[str]] = None) -> list:
    """rclpy.init for a command-line tool (topic_tool, param_client, node_tool, bag play): SIGINT
    and SIGTERM append to the returned list, which the tool's loops check, so Ctrl-C ends it
    between two spins, quietly (rclpy's own handler shut the context down under a waiting
    spin: "RCLError: failed to initialize wait set" and a 20-line traceback); a second one
    raises KeyboardInterrupt."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop: list = []
    _stop_on_signals(stop)
    return stop


POLL_CALL_S = 150e-6
"""A ``spin_once`` with timeout 0 takes about 75 us here when nothing is pending (measured
2026-12-23; it dispatches at most one event): closer than this to a deadline the loop waits for
it on the steady clock alone, so that a tick is not late by a call."""


def _spin_ticking(executor, tickers: Sequence, running: Callable[[], bool],
                  deliver: Callable[[], None]) -> None:
    """Spin ``executor`` while ``running()``, ticking each ``deadlines.DeadlineTicker`` at its
    deadline: poll the executor (``spin_once`` with timeout 0) until ``POLL_CALL_S`` before the
    next deadline, then wait for it on the steady clock and poll the tickers; ``deliver`` (the
    intra-process deliveries) after each."""
    start = time.monotonic()
    for ticker in tickers:
        ticker.start(start)
    while running():
        deadline = tickers[0].deadline
        for ticker in tickers:
            deadline = min(deadline, ticker.deadline)
        if deadline - time.monotonic() > POLL_CALL_S:
            executor.spin_once(timeout_sec=0.0)
        else:
            while time.monotonic() < deadline:
                pass
        deliver()
        now = time.monotonic()
        for ticker in tickers:
            ticker.poll(now)
        deliver()


def run_node(factory: Callable[[], object], args: Optional[list[str]] = None) -> int:
    return run_nodes([factory], args)


def _no_deliveries() -> None:
    """The ``deliver`` of a process without intra-process delivery."""


def _node_args(factory, args: list[str]) -> list[str]:
    """The command line a node built by ``factory`` reads: the process's (unless the factory
    is a partial with ``use_global_arguments=False``) and its own ``cli_args``."""
    keywords = getattr(factory, "keywords", {})
    own = list(keywords.get("cli_args") or [])
    return own if keywords.get("use_global_arguments", True) is False else [*args, "--", *own]


def _help(factories: Sequence, program: Optional[str]) -> str:
    texts = []
    for factory in factories:
        module = sys.modules.get(getattr(getattr(factory, "func", factory), "__module__", ""))
        name = program or getattr(factory, "__name__", "node")
        texts.append(f"usage: {name} [--ros-args [--params-file FILE] [-p NAME:=VALUE]... "
                     f"[-r FROM:=TO]...]\n\n{(module.__doc__ or '').strip()}\n\nIts parameters "
                     "while it runs: scripts/param.sh list|describe|dump NODE")
    return "\n\n".join(texts)


def run_nodes(factories: Sequence[Callable[[], object]], args: Optional[list[str]] = None,
              intra_process: bool = False) -> int:
    """``run_node`` for several nodes in one process on one EventsExecutor (composition: see
    adaptive_control_ros.nodes.container); the process ends when one of them has finished.
    ``intra_process``: the nodes' messages to each other go by ``intra_process.IntraProcess``,
    run between two executor calls (refused, exit code 2, on a middleware other than Fast
    DDS)."""
    argv = list(sys.argv if args is None else args)
    program = Path(argv[0]).name if args is None and argv else None
    name_of = lambda factory: program or getattr(factory, "__name__", "node")  # noqa: E731
    if any(a in ("-h", "--help") for a in user_arguments(argv[1 if args is None else 0:])):
        print(_help(factories, program))
        return 0
    for factory in factories:
        missing = missing_params_file(_node_args(factory, argv))
        if missing is not None:
            print(f"{name_of(factory)}: no params file {missing}", file=sys.stderr)
            return 2
    profile = (tempfile.TemporaryDirectory(prefix="intra_process_") if intra_process
               else contextlib.nullcontext())
    with profile as profile_dir:  # the participant profile lives as long as the process
        if intra_process:
            use_participant_profile(Path(profile_dir))
        stop = init_tool(args)
        if intra_process:
            try:
                check_middleware(get_rmw_implementation_identifier())
            except ValueError as err:
                print(f"{name_of(factories[0])}: {err}", file=sys.stderr)
                rclpy.try_shutdown()
                return 2
        return _run(factories, argv, name_of, stop, intra_process)


def _run(factories, argv, name_of, stop, intra_process: bool) -> int:
    nodes = []
    try:
        for factory in factories:
            nodes.append(factory())
            for warning in check_undeclared(nodes[-1], _node_args(factory, argv)):
                nodes[-1].get_logger().warning(warning)
    except STARTUP_REFUSALS as err:
        print(f"{name_of(factory)}: refused to start: {err}", file=sys.stderr)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        return getattr(err, "exit_code", 2)
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    deliveries = IntraProcess(nodes) if intra_process else None
    deliver = deliveries.deliver if deliveries else _no_deliveries
    queued = (lambda: bool(deliveries.queue)) if deliveries else (lambda: False)  # noqa: E731
    finished = lambda: any(getattr(node, "finished", False) for node in nodes)  # noqa: E731
    tickers = [ticker for node in nodes for ticker in getattr(node, "deadline_tickers", ())]
    try:
        running = lambda: not stop and rclpy.ok() and not finished()  # noqa: E731
        if tickers:
            _spin_ticking(executor, tickers, running, deliver)
        while running():  # (no tickers)
            deliver()
            executor.spin_once(timeout_sec=0.0 if queued() else SPIN_TIMEOUT_S)
        if finished():
            deadline = time.monotonic() + LINGER_S
            while time.monotonic() < deadline:
                deliver()
                executor.spin_once(timeout_sec=0.0 if queued() else 0.05)
            acked_by = time.monotonic() + ACK_TIMEOUT_S  # one budget for all publishers
            for publisher in (p for node in nodes for p in node.publishers):
                left = max(0.0, acked_by - time.monotonic())
                publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if deliveries:
            nodes[0].get_logger().info(deliveries.summary())
        try:
            for node in nodes:
                if hasattr(node, "on_stop"):
                    node.on_stop(executor)
        finally:
            # destroy the nodes while their executor lives: destroy_node wakes the executor,
            # and waking a shut-down EventsExecutor was seen to spin forever
            for node in nodes:
                node.destroy_node()
            executor.shutdown()
            rclpy.try_shutdown()
    return 0
