"""``biaxial`` commands run inside the calling process, each in its own thread: the
workflow's simulation jobs (Snakemake ``run:`` rules executed in threads of the Snakemake
process, docs/workflow.md, "How jobs run").

A command's ``sys.stdout`` and ``sys.stderr`` (its ``print``, its one-line error, Python's
``warnings``, which print to ``sys.stderr``) go to its job's log file: both streams are
replaced once, process-wide, by :class:`ThreadStreams`, which writes each thread's text to
the file set for that thread and everything else to the stream it replaced. The command's
exit code is that of ``biaxial.commands.main`` (an argument error's 2 included); a non-zero one
raises :class:`CommandFailed` with the stage, what failed, the exit code, the log and the
log's last lines, the message a shell job prints. :func:`unthrottle_local_scheduler` keeps
Snakemake's own thread, which shares the GIL with those commands, from busying itself.
"""

from __future__ import annotations

import io
import sys
import threading
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

TAIL_LINES = 3  # lines of the log repeated in the failure's message


class CommandFailed(Exception):
    """A command run in-process ended with a non-zero exit code."""


class ThreadStreams(io.TextIOBase):
    """A text stream writing to the current thread's target, else to ``fallback``."""

    def __init__(self, fallback: TextIO, targets: threading.local) -> None:
        super().__init__()
        self.fallback = fallback
        self._targets = targets

    def _stream(self) -> TextIO:
        return getattr(self._targets, "stream", None) or self.fallback

    def write(self, text: str) -> int:
        return self._stream().write(text)

    def flush(self) -> None:
        self._stream().flush()

    def writable(self) -> bool:
        return True

    def isatty(self) -> bool:
        return self._stream().isatty()

    def fileno(self) -> int:
        return self.fallback.fileno()

    @property
    def encoding(self) -> str:  # type: ignore[override]
        return getattr(self.fallback, "encoding", "utf-8")


_targets = threading.local()
_install = threading.Lock()


def install_streams() -> None:
    """Replace ``sys.stdout`` and ``sys.stderr`` by thread-dispatching streams (once)."""
    with _install:
        if not isinstance(sys.stdout, ThreadStreams):
            sys.stdout = ThreadStreams(sys.stdout, _targets)
        if not isinstance(sys.stderr, ThreadStreams):
            sys.stderr = ThreadStreams(sys.stderr, _targets)


def run_logged(argv: Sequence[str], log: TextIO) -> int:
    """``biaxial argv`` in this thread, its output to ``log``; its exit code (an unexpected
    exception: its traceback in the log, exit code 1)."""
    from biaxial.commands import main

    install_streams()
    _targets.stream = log
    try:
        return main([str(arg) for arg in argv])
    except SystemExit as exc:  # argparse's usage errors
        return exc.code if isinstance(exc.code, int) else 1
    except Exception:  # noqa: BLE001 - any other failure of the command is its job's failure
        traceback.print_exc(file=log)
        return 1
    finally:
        log.flush()
        _targets.stream = None


def run_commands(commands: Sequence[Sequence[str]], log: str | Path, failure: str) -> None:
    """Each ``biaxial`` command of ``commands`` in turn, in this thread, all writing to the
    log file ``log`` (made anew); stops at the first that fails and raises CommandFailed:
    ``<failure> (exit <code>); log: <log>`` and the log's last lines."""
    log = Path(log)
    log.parent.mkdir(parents=True, exist_ok=True)
    code = 0
    with log.open("w") as stream:
        for argv in commands:
            code = run_logged(argv, stream)
            if code:
                break
    if code:
        tail = log.read_text().splitlines()[-TAIL_LINES:]
        raise CommandFailed("\n".join([f"{failure} (exit {code}); log: {log}", *tail]))


def unthrottle_local_scheduler(workflow: Any) -> None:
    """Drop Snakemake's job-rate limiter (``--max-jobs-per-timespan``, 100/1s by default) from
    a local run of ``workflow`` (the Snakefile's ``workflow`` object, at ``onstart``).

    With the limiter, every scheduling round that leaves ready jobs waiting arms a timer that
    wakes the scheduler again a timespan later, and every job that finishes wakes it once
    more, which starts another such chain: while jobs wait for cores, the scheduler runs about
    one round a second per job finished so far, each over all ready jobs. In a run of
    hundreds of jobs on few cores Snakemake's own thread then takes a large share of a core
    and holds the GIL that the simulation threads need between their kernel calls
    (docs/workflow.md, "Snakemake's job-rate limiter"). A local run starts at most
    ``--cores`` jobs at a time, so the limit has nothing to protect there; a cluster run
    keeps it. A Snakemake without the attribute is left as it is.
    """
    scheduler = getattr(workflow, "scheduler", None)
    if workflow.local_exec and getattr(scheduler, "job_rate_limiter", None) is not None:
        scheduler.job_rate_limiter = None
