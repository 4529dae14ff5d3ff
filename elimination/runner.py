"""A computation that can be stopped at its deadline: :func:`run_killable`.

The elimination methods poll their clock between steps, but a single FLINT
call (a resultant, a factorisation, one big multiplication) runs in C and
cannot be interrupted from inside the process. So :func:`rpinn.elimination.derive.derive`
runs every method attempt through :func:`run_killable`: the work runs in a
forked child process, its result (or its :class:`~rpinn.elimination.arr.RpinnError`)
is pickled back through a pipe, and the child is killed with ``SIGKILL`` when
the deadline passes. The parent then raises the time-budget error itself, so a
budget of ``S`` seconds ends after ``S`` seconds plus the grace the caller
allows (the methods' own polling usually stops them earlier, with a message
naming the step they were in).

The child is a plain ``os.fork`` (not a :mod:`multiprocessing` process), so it
also works inside daemonic worker processes; it leaves through ``os._exit``
(no ``atexit`` handlers, no buffered output of the parent flushed twice).
Where ``os.fork`` does not exist, or when ``RPINN_NO_FORK=1`` is set (for
profilers and debuggers), the work runs in-process and only the methods' own
polling bounds it.

>>> run_killable(lambda: 6 * 7, 5.0, where="answer")
42
"""
from __future__ import annotations

import os
import pickle
import select
import signal
import time
from typing import Callable, TypeVar

from .arr import EliminationError, RpinnError
from .arr import errors as _errors

__all__ = ["run_killable", "run_parallel", "Killed", "forking", "cores"]

T = TypeVar("T")


class Killed(Exception):
    """The child ran past its deadline and was killed (the caller words the budget error)."""

    def __init__(self, seconds: float):
        super().__init__(f"killed after {seconds:.3g} s")
        self.seconds = seconds


def forking() -> bool:
    """Does :func:`run_killable` run its work in a child process here?"""
    return hasattr(os, "fork") and os.environ.get("RPINN_NO_FORK", "") in ("", "0")


def _die_with_parent(parent: int) -> None:
    """In a forked child: be killed when the parent dies (Linux ``PR_SET_PDEATHSIG``), so that a method
    killed at its deadline does not leave its workers running; elsewhere a no-op."""
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        return
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def cores() -> int:
    """The CPU cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _encode(exc: BaseException) -> tuple:
    if isinstance(exc, RpinnError):
        return ("rpinn", type(exc).__name__, exc.what, exc.file, exc.where, exc.fix)
    return ("other", type(exc).__name__, str(exc).splitlines()[0] if str(exc) else "")


def _decode(payload: tuple, where: str) -> BaseException:
    if payload[0] == "rpinn":
        _tag, cls_name, what, file, place, fix = payload
        cls = getattr(_errors, cls_name, None)
        if not (isinstance(cls, type) and issubclass(cls, RpinnError)):
            cls = EliminationError
        return cls(what, file=file, where=place, fix=fix)
    _tag, cls_name, text = payload
    if cls_name == "MemoryError":
        return EliminationError("out of memory", where=where,
                                fix="lower --max-terms, or try another --method")
    return EliminationError(f"{cls_name}: {text}", where=where,
                            fix="this is a bug in rpinn; please report it with the model")


def run_killable(fn: Callable[[], T], seconds: float, *, where: str) -> T:
    """``fn()`` in a forked child, killed after ``seconds`` (wall clock).

    Returns what ``fn`` returned (it must pickle). An :class:`RpinnError` raised
    by ``fn`` is raised again here, with its class, place and fix; any other
    exception becomes an :class:`EliminationError` naming ``where``.

    Raises
    ------
    Killed
        The deadline passed before the child answered (it has been killed).
    """
    if not forking():
        try:
            return fn()
        except RpinnError:
            raise
        except Exception as exc:  # noqa: BLE001 - the same message as from a child
            raise _decode(_encode(exc), where) from None
    start = time.perf_counter()
    return _collect([_fork(fn)], seconds, start, where, "the elimination process")[0]


def _fork(fn: Callable[[], T], close=()) -> tuple[int, int]:
    """``(pid, read end of its pipe)`` of a forked child that runs ``fn`` and sends back its pickled
    result or error; it leaves through ``os._exit`` and dies with this process."""
    read, write = os.pipe()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # the child: compute, send, leave without running the parent's exit handlers
        code = 0
        try:
            _die_with_parent(parent)
            os.close(read)
            for fd in close:
                os.close(fd)
            try:
                payload = ("ok", fn())
            except BaseException as exc:  # noqa: BLE001 - everything goes back to the parent
                payload = ("error", _encode(exc))
            try:
                data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
            except Exception as exc:  # noqa: BLE001 - an unpicklable result is a bug
                data = pickle.dumps(("error", _encode(exc)))
            view = memoryview(data)
            while view:
                view = view[os.write(write, view):]
            os.close(write)
        except BaseException:  # noqa: BLE001 - nothing may escape the child
            code = 1
        finally:
            os._exit(code)
    os.close(write)
    return pid, read


def _collect(kids: list[tuple[int, int]], seconds: float, start: float, where: str, who: str) -> list:
    """The results of the children ``kids`` (from :func:`_fork`), in order; all of them are killed when
    ``seconds`` since ``start`` have passed (:class:`Killed`), and reaped in any case."""
    chunks: dict[int, list[bytes]] = {fd: [] for _pid, fd in kids}
    open_fds = set(chunks)
    try:
        while open_fds:
            left = seconds - (time.perf_counter() - start)
            if left <= 0:
                raise Killed(time.perf_counter() - start)
            ready, _w, _x = select.select(sorted(open_fds), [], [], min(left, 3600.0))  # no huge timeouts
            for fd in ready:
                chunk = os.read(fd, 1 << 20)
                if chunk:
                    chunks[fd].append(chunk)
                else:
                    open_fds.discard(fd)
    finally:
        for pid, fd in kids:
            os.close(fd)
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:  # pragma: no cover - already gone
                pass
            os.waitpid(pid, 0)
    out = []
    for _pid, fd in kids:
        if not chunks[fd]:
            raise EliminationError(f"{who} died without an answer (out of memory?)", where=where,
                                   fix="lower --max-terms, or try another --method")
        status, value = pickle.loads(b"".join(chunks[fd]))
        if status != "ok":
            raise _decode(value, where)
        out.append(value)
    return out


def run_parallel(fns: list[Callable[[], T]], seconds: float, *, where: str) -> list[T]:
    """Every ``fns[k]()`` in its own forked child at the same time; their results, in order.

    The children are killed when the ``seconds`` run out (:class:`Killed`); an error of one of them
    is raised here, as in :func:`run_killable`, once all have ended. Without ``fork`` they run one
    after another in this process.
    """
    if not forking() or len(fns) < 2:
        return [run_killable(fn, seconds, where=where) if forking() else fn() for fn in fns]
    start = time.perf_counter()
    kids: list[tuple[int, int]] = []
    for fn in fns:
        kids.append(_fork(fn, close=[fd for _pid, fd in kids]))
    return _collect(kids, seconds, start, where, "a worker process")
