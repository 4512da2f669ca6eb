"""The integer master in a separate process, so that it searches while the caller goes on.

SCIP and the labeling are single-threaded: on a machine with two cores, one of them idles for
most of a column generation solve. :class:`BackgroundRepair` runs
:func:`~formulations.repair.repair` in a fresh interpreter (``python -m
formulations.background``); :func:`decomp.solve.solve` starts one at the end of the root column
generation, on the root LP's paths, while it dives, solves its own integer master and branches
(docs/benchmarks.md, "A concurrent integer master").

A fresh interpreter rather than :mod:`multiprocessing`: ``fork`` would copy the caller's HiGHS
and numba threads' state into the child, and ``spawn``/``forkserver`` re-import the caller's
main module, which breaks scripts that lack an ``if __name__ == "__main__"`` guard. The
request and the result travel as pickles through temporary files; the plan it returns is an
ordinary :class:`~formulations.repair.RepairResult`, to be checked like any other.
"""

from __future__ import annotations

import logging
import os
import pickle
import shutil
import signal
import socket
import stat
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from instances import Instance

from .plan import Sortie
from .repair import RepairResult, repair

#: The environment variable that gives the child its parent's process id.
PARENT_ENV = "UAVDECOMP_BACKGROUND_PARENT"

#: The prefix of a child's temporary folder, and the file in it that names the process ids of
#: its parent and (once started) of the child, and what they are numbered in (for
#: :func:`remove_stale_folders`).
FOLDER_PREFIX = "uavdecomp-bg-"
PIDS_FILE = "pids"

log = logging.getLogger("uavdecomp")


class BackgroundRepair:
    """:func:`~formulations.repair.repair` ``(inst, n_uavs, sorties, **kwargs)`` running in a
    child process.

    Parameters
    ----------
    inst, n_uavs, sorties, **kwargs
        The arguments of :func:`~formulations.repair.repair` (``time_limit`` among them: the
        child stops by itself; :meth:`result` waits at most ``grace_s`` longer).
    grace_s
        Seconds allowed beyond ``time_limit`` for the child to start, build its model and
        write the result before :meth:`result` gives up on it.
    progress
        The child tells when its search finds a plan and its objective
        (:meth:`since_last_plan`, :meth:`latest_objective`; a file it writes at each new
        incumbent of the selection, through ``repair(on_best=…)``).

    Notes
    -----
    Ctrl-C reaches the child too (it is in the caller's process group): SCIP stops and the child
    still writes its best plan, which :meth:`result` then returns. On Linux the child also ends
    when the caller dies without collecting it (killed, or its terminal closed): its search
    would otherwise run on, to its time limit or without one, on a core no one reads. The
    temporary folder of a caller killed that way cannot be removed by it; a later
    :class:`BackgroundRepair` of the same user, host and temporary folder removes it
    (:func:`remove_stale_folders`).
    """

    def __init__(self, inst: Instance, n_uavs: int, sorties: Sequence[Sortie], *,
                 grace_s: float = 10.0, progress: bool = False, **kwargs: Any) -> None:
        try:
            remove_stale_folders()
        except Exception as exc:  # housekeeping only: never a reason for a solve to fail
            log.debug("stale background folders not swept: %s", exc)
        self._dir = tempfile.TemporaryDirectory(prefix=FOLDER_PREFIX)
        self._write_pids()                # (the parent's alone until the child has started)
        self._out = Path(self._dir.name) / "result.pkl"
        self._progress = Path(self._dir.name) / "progress"
        request = Path(self._dir.name) / "request.pkl"
        with request.open("wb") as f:
            pickle.dump((inst, int(n_uavs), list(sorties), kwargs), f)
        limit = kwargs.get("time_limit")
        self.deadline = None if limit is None else time.perf_counter() + float(limit) + grace_s
        self.started = time.perf_counter()
        # stderr to a file, not a pipe: a full pipe would block the child
        self._err = (Path(self._dir.name) / "stderr.txt").open("wb")
        self._proc: subprocess.Popen[bytes] | None = subprocess.Popen(
            [sys.executable, "-m", "formulations.background", str(request), str(self._out),
             *([str(self._progress)] if progress else [])],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=self._err,
            env={**os.environ, PARENT_ENV: str(os.getpid())})
        #: The child's process id.
        self.pid = self._proc.pid
        self._write_pids(self.pid)
        #: Whether the result was collected (or the child cancelled): nothing more to wait for.
        self.collected = False
        #: Why no result came (None while it runs or after a result).
        self.error: str | None = None
        #: Whether Ctrl-C stopped the child before SCIP had a plan (then :attr:`error` says so).
        self.interrupted = False
        #: Wall seconds from the start to the collected result.
        self.wall_s: float | None = None

    def _write_pids(self, child: int | None = None) -> None:
        """Name this process (and the child) in the folder, for :func:`remove_stale_folders`
        (written whole and moved into place: a sweep reads all of it or nothing)."""
        try:
            pids = Path(self._dir.name) / PIDS_FILE
            part = pids.with_suffix(".part")
            ids = f"{os.getpid()}" + ("" if child is None else f" {child}")
            part.write_text(f"{ids} {_id_space()}\n")
            part.replace(pids)
        except OSError as exc:            # (housekeeping only; the folder is then kept)
            log.debug("no %s written: %s", PIDS_FILE, exc)

    def done(self) -> bool:
        """Whether the child has finished (its result can be collected without waiting)."""
        return self._proc is None or self._proc.poll() is not None

    def since_last_plan(self) -> float | None:
        """Seconds since the child's search found its latest plan (the selection's, under
        the optimistic relay); None before its first one, once it is collected, or without
        ``progress``."""
        if self.collected:
            return None
        try:
            return max(0.0, time.time() - self._progress.stat().st_mtime)
        except OSError:
            return None

    def latest_objective(self) -> float | None:
        """The MILP objective of the child's latest plan (the selection's, under the
        optimistic relay: its exact completion may score less); None as for
        :meth:`since_last_plan`."""
        if self.collected:
            return None
        try:
            text = self._progress.read_text()
            return float(text) if text.endswith("\n") else None
        except (OSError, ValueError):             # (none yet)
            return None

    def result(self, timeout: float | None = 0.0) -> RepairResult | None:
        """The child's result, waiting at most ``timeout`` seconds (None: until it ends or
        its deadline passes); None while it runs, after a failure (:attr:`error` says why)
        or once it was cancelled. A result is returned once; later calls give None."""
        if self.collected or self._proc is None:
            return None
        wait = timeout
        if self.deadline is not None:
            left = max(0.0, self.deadline - time.perf_counter())
            wait = left if wait is None else min(wait, left)
        try:
            self._proc.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            if self.deadline is None or time.perf_counter() < self.deadline:
                return None
            self.error = "the background integer master did not end in time"
            self.cancel()
            return None
        return self._collect()

    def _collect(self) -> RepairResult | None:
        assert self._proc is not None
        self.collected = True
        self.wall_s = time.perf_counter() - self.started
        self._close()
        stderr = (Path(self._dir.name) / "stderr.txt").read_text(errors="replace")
        try:
            with self._out.open("rb") as f:
                kind, value = pickle.load(f)
        except (OSError, EOFError, pickle.UnpicklingError):
            tail = stderr.strip().splitlines()[-1:] or ["no output"]
            self.error = f"the background integer master failed: {tail[0]}"
            return None
        finally:
            self._dir.cleanup()
        if kind == "interrupted":
            self.interrupted = True
            self.error = "the background integer master was interrupted before it had a plan"
            return None
        if kind != "ok":
            self.error = f"the background integer master failed: {value}"
            return None
        return value

    def interrupt(self) -> None:
        """Ask the child to stop now and write its best plan so far (a SIGINT: SCIP stops as
        on Ctrl-C); :meth:`result` then collects it."""
        if self._proc is not None and self._proc.poll() is None:
            self._proc.send_signal(signal.SIGINT)

    def cancel(self) -> None:
        """Stop the child (if it still runs) and discard its result."""
        self.collected = True
        if self._proc is not None and self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()
        self._close()
        self._dir.cleanup()

    def _close(self) -> None:
        self._proc = None
        self._err.close()

    def __del__(self) -> None:
        if getattr(self, "_proc", None) is not None:
            self.cancel()

    def __enter__(self) -> BackgroundRepair:
        return self

    def __exit__(self, *exc: object) -> None:
        self.cancel()


def _id_space() -> str:
    """What the process ids written here are numbered in: the host and, on Linux, the pid
    namespace (ids written on another host or in another container that shares the
    temporary folder mean nothing here)."""
    try:
        space = os.readlink("/proc/self/ns/pid")
    except OSError:
        space = "-"
    return f"{socket.gethostname()}/{space}".replace(" ", "_")


def _alive(pid: int) -> bool:
    """Whether process ``pid`` may still run: it exists and (where ``/proc`` tells) is not
    a zombie; another user's process counts as alive (POSIX only)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (OSError, OverflowError):      # (not ours to signal, or no such id: keep)
        return True
    try:
        state = Path(f"/proc/{pid}/stat").read_bytes().rsplit(b")", 1)[1].split()[0]
    except (OSError, IndexError):         # (no /proc: kill's answer stands)
        return True
    return state not in (b"Z", b"X")


def _pids_of(folder: Path) -> tuple[list[int], str] | None:
    """The ids and their space that ``folder``'s :data:`PIDS_FILE` names; None unless the
    folder is a private directory of this user holding such a regular file."""
    try:
        st = folder.lstat()
        if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o077:
            return None
        f = folder / PIDS_FILE
        if not stat.S_ISREG(f.lstat().st_mode):
            return None
        with f.open("rb") as g:
            *ids, space = g.read(256).decode().split()
        return [int(i) for i in ids], space
    except (OSError, ValueError):         # (ValueError: UnicodeDecodeError among them)
        return None


def remove_stale_folders(root: str | Path | None = None) -> list[Path]:
    """Remove the temporary folders of :class:`BackgroundRepair` children whose parent and
    child have both ended without removing them (a caller killed with SIGKILL).

    Parameters
    ----------
    root
        Where the folders are (default: :func:`tempfile.gettempdir`).

    Returns
    -------
    list of Path
        The folders removed (none but on POSIX systems). A folder is removed only when it
        is a private directory of this user whose :data:`PIDS_FILE` was written on this
        host in this pid namespace and names processes that have all ended (a zombie
        counts as ended only where ``/proc`` says so). A folder without that file (being
        set up, or not made by this module) is kept, and so is one whose process id an
        unrelated process has taken since: the rule errs on the side of leaving a folder
        behind.
    """
    removed: list[Path] = []
    if os.name != "posix":                # (os.kill(pid, 0) is no existence test there)
        return removed
    here = _id_space()
    try:
        folders = sorted(Path(root or tempfile.gettempdir()).glob(FOLDER_PREFIX + "*"))
    except OSError:                                  # pragma: no cover - unreadable root
        return removed
    for folder in folders:
        named = _pids_of(folder)
        if named is None:
            continue
        pids, space = named
        if space != here or not 1 <= len(pids) <= 2 or min(pids) <= 0 or \
                any(_alive(p) for p in pids):
            continue
        shutil.rmtree(folder, ignore_errors=True)
        if not folder.exists():
            removed.append(folder)
            log.debug("removed %s, left behind by a background integer master", folder)
    return removed


def _die_with_parent() -> None:
    """End this process when its parent does (Linux: ``PR_SET_PDEATHSIG``; elsewhere
    nothing)."""
    parent = os.environ.get(PARENT_ENV)
    if not sys.platform.startswith("linux") or parent is None:
        return
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        # PR_SET_PDEATHSIG (1); the signal comes when the thread that started this process
        # ends, which for a solve is the one that collects its children before it returns
        if libc.prctl(1, int(signal.SIGKILL), 0, 0, 0) != 0:   # pragma: no cover
            return
    except (OSError, AttributeError):                           # pragma: no cover - no prctl
        return
    try:
        os.kill(int(parent), 0)
    except ProcessLookupError:            # (it died before the call: no signal will come)
        os._exit(1)
    except (OSError, ValueError):         # pragma: no cover - not ours to signal: alive
        pass


def _main(argv: Sequence[str]) -> int:
    _die_with_parent()
    # interrupt() is a SIGINT from the parent: honour it even where the parent started with
    # SIGINT ignored (nohup, a background job of a shell), which the child would inherit
    signal.signal(signal.SIGINT, signal.default_int_handler)
    request, out = Path(argv[0]), Path(argv[1])
    with request.open("rb") as f:
        inst, n_uavs, sorties, kwargs = pickle.load(f)
    if len(argv) > 2:
        progress = Path(argv[2])

        def found(objective: float) -> None:
            # (its time is what the parent reads: BackgroundRepair.since_last_plan; written
            # whole and then moved, so that the parent never reads half an objective)
            try:
                part = progress.with_suffix(".part")
                part.write_text(f"{objective!r}\n")
                part.replace(progress)
            except OSError:
                pass                      # (progress only: the search goes on)

        kwargs = {**kwargs, "on_best": found}
    try:
        outcome: tuple[str, Any] = ("ok", repair(inst, n_uavs, sorties, **kwargs))
    except KeyboardInterrupt:            # Ctrl-C before SCIP took over its signal
        outcome = ("interrupted", None)
    except Exception as exc:   # reported to the caller, who goes on without this plan
        outcome = ("error", f"{type(exc).__name__}: {exc}")
    tmp = out.with_suffix(".part")
    with tmp.open("wb") as g:
        pickle.dump(outcome, g)
    tmp.replace(out)                      # the caller never reads half a result
    return 0


if __name__ == "__main__":  # pragma: no cover - run as a child process
    sys.exit(_main(sys.argv[1:]))


__all__ = ["BackgroundRepair", "remove_stale_folders"]
