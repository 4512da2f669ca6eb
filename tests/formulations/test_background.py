"""The integer master in a child process: the same plan as in process, failures reported."""

from __future__ import annotations

import os
import pickle
import sys
import time
from pathlib import Path
from typing import Any

import pytest

import instances
from decomp.lp_bound import lp_bound
from formulations.background import (
    PIDS_FILE,
    BackgroundRepair,
    _alive,
    _id_space,
    remove_stale_folders,
)
from formulations.check import check
from formulations.repair import repair
from tests.tiny import TINY, instance_doc


@pytest.mark.parametrize(("name", "uavs"), [("tiny-relay", 2), ("tiny-relay2", 3)])
def test_background_master_returns_the_hand_optimum(name: str, uavs: int) -> None:
    inst = instances.parse(instance_doc(name))
    master = lp_bound(inst, uavs).master
    assert master is not None
    pool = [c.sortie for c in master.columns]
    here = repair(inst, uavs, pool, time_limit=20, relay="optimistic", rounding=1.0)
    bg = BackgroundRepair(inst, uavs, pool, time_limit=20, relay="optimistic", rounding=1.0,
                          params={"separating/maxroundsroot": 0})
    res = bg.result(timeout=None)
    assert bg.collected and bg.error is None and res is not None
    assert res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(res.objective, abs=1e-6)
    assert res.objective == pytest.approx(TINY[name][1][uavs][2], abs=1e-6)
    assert res.objective == pytest.approx(here.objective, abs=1e-6)
    assert bg.wall_s is not None and bg.wall_s > 0
    assert bg.result() is None          # a result is handed out once


def test_the_child_tells_when_it_found_its_latest_plan() -> None:
    # before its first plan (here: while its interpreter starts) and once collected, None;
    # after its search found plans, the seconds since the latest one, which grow
    inst = instances.parse(instance_doc("tiny-relay"))
    master = lp_bound(inst, 2).master
    assert master is not None
    bg = BackgroundRepair(inst, 2, [c.sortie for c in master.columns], time_limit=20,
                          relay="optimistic", progress=True)
    assert bg.since_last_plan() is None and bg.latest_objective() is None
    t0 = time.perf_counter()
    while not bg.done() and time.perf_counter() - t0 < 30:
        time.sleep(0.05)
    first = bg.since_last_plan()
    assert first is not None and 0.0 <= first < 30
    time.sleep(0.2)
    second = bg.since_last_plan()
    assert second is not None and second >= first + 0.1
    # the latest plan's MILP objective: the selection's (optimistic relay), at least the
    # exact completion's, the hand optimum here
    latest = bg.latest_objective()
    res = bg.result(timeout=None)
    assert res is not None and res.milp_objective is not None and latest is not None
    assert latest >= res.milp_objective - 1e-9
    assert res.objective == pytest.approx(TINY["tiny-relay"][1][2][2], abs=1e-6)
    assert bg.since_last_plan() is None and bg.latest_objective() is None
    # without progress the child says nothing
    quiet = BackgroundRepair(inst, 2, [c.sortie for c in master.columns], time_limit=20,
                             relay="optimistic")
    t0 = time.perf_counter()
    while not quiet.done() and time.perf_counter() - t0 < 30:
        time.sleep(0.05)
    assert quiet.done() and quiet.since_last_plan() is None     # (before it is collected)
    assert quiet.latest_objective() is None
    assert quiet.result(timeout=None) is not None


def test_background_failure_is_reported_not_raised() -> None:
    # repair refuses the rounding share 0: the child reports the ValueError, the caller goes on
    inst = instances.parse(instance_doc("tiny-hover"))
    bg = BackgroundRepair(inst, 1, [], time_limit=5, rounding=0.0)
    assert bg.result(timeout=None) is None
    assert bg.collected
    assert bg.error is not None and "ValueError" in bg.error and "rounding must be" in bg.error


def test_a_running_child_is_polled_then_cancelled(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # the child needs at least its interpreter's start (imports of numpy, SCIP, HiGHS), so a
    # poll right after the launch finds it running; cancel kills it, nothing is collected later
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))   # (its sweep: this folder only)
    inst = instances.load("sf-small")
    bg = BackgroundRepair(inst, 3, [], time_limit=30)
    t0 = time.perf_counter()
    assert bg.result(timeout=0.0) is None and not bg.collected
    # its folder names both processes, and a sweep keeps it while they run
    folder = Path(bg._dir.name)
    assert folder.parent == tmp_path
    parent, child, space = (folder / PIDS_FILE).read_text().split()
    assert (int(parent), int(child), space) == (os.getpid(), bg.pid, _id_space())
    assert folder not in remove_stale_folders(folder.parent) and folder.exists()
    bg.cancel()
    assert bg.collected and bg.done() and bg.result(timeout=None) is None
    assert time.perf_counter() - t0 < 5.0 and not folder.exists()


def test_the_child_reports_an_interrupt_before_scip(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # the child's entry point in this process: Ctrl-C in repair (before SCIP catches it) is
    # written as an interrupt, an error as its message, a result as itself
    import formulations.background as bg_module

    inst = instances.parse(instance_doc("tiny-hover"))
    request, out = tmp_path / "request.pkl", tmp_path / "result.pkl"
    request.write_bytes(pickle.dumps((inst, 1, [], {"time_limit": 5})))

    def interrupted(*a: Any, **k: Any) -> Any:
        raise KeyboardInterrupt

    monkeypatch.setattr(bg_module, "repair", interrupted)
    assert bg_module._main([str(request), str(out)]) == 0
    assert pickle.loads(out.read_bytes()) == ("interrupted", None)
    monkeypatch.setattr(bg_module, "repair", lambda *a, **k: 1 / 0)
    bg_module._main([str(request), str(out)])
    assert pickle.loads(out.read_bytes()) == ("error", "ZeroDivisionError: division by zero")


def test_the_child_honours_an_interrupt_even_when_started_with_sigint_ignored(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # a parent under nohup or in a shell's background job starts its children with SIGINT
    # ignored: interrupt() then did nothing, and the child ran to its time limit
    import signal

    import formulations.background as bg_module

    inst = instances.parse(instance_doc("tiny-hover"))
    request, out = tmp_path / "request.pkl", tmp_path / "result.pkl"
    request.write_bytes(pickle.dumps((inst, 1, [], {"time_limit": 5})))
    seen: list[Any] = []

    def looking(*a: Any, **k: Any) -> Any:
        seen.append(signal.getsignal(signal.SIGINT))
        raise ZeroDivisionError

    monkeypatch.setattr(bg_module, "repair", looking)
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        bg_module._main([str(request), str(out)])
    finally:
        signal.signal(signal.SIGINT, before)
    assert seen == [signal.default_int_handler]


def test_ctrl_c_reaches_the_child_and_ends_it_cleanly() -> None:
    # SIGINT to the child while it builds or solves (Ctrl-C, or interrupt()): it ends by
    # itself, either interrupted before SCIP had a plan or with SCIP's plan so far (SCIP
    # catches the signal), long before its time limit
    inst = instances.load("sf-small")
    master = lp_bound(inst, 3, time_limit=8).master
    assert master is not None
    pool = [c.sortie for c in master.columns]
    bg = BackgroundRepair(inst, 3, pool, time_limit=60, relay="optimistic", rounding=1.0)
    time.sleep(3.0)                       # past the interpreter's start
    assert not bg.done()
    t0 = time.perf_counter()
    bg.interrupt()
    res = bg.result(timeout=30)
    assert bg.collected and time.perf_counter() - t0 < 30
    bg.interrupt()                        # nothing left to interrupt: no error
    if res is None:
        assert bg.interrupted and "interrupted" in (bg.error or "")
    else:
        assert res.status == "userinterrupt"


_PARENT = """
import time
import instances
from decomp.lp_bound import lp_bound
from formulations.background import BackgroundRepair
inst = instances.load("sf-micro")
pool = [c.sortie for c in lp_bound(inst, 3, time_limit=60).master.columns]
bg = BackgroundRepair(inst, 3, pool, time_limit=60, relay="optimistic", progress=True)
while bg.since_last_plan() is None and not bg.done():
    time.sleep(0.05)
print(bg.pid, bg._dir.name, flush=True)
time.sleep(120)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_the_child_ends_when_its_parent_is_killed(tmp_path: Path) -> None:
    # sf-micro with 3 UAVs over its root pool: the optimistic selection would run to its 60 s
    # limit (test_repair's Ctrl-C test); once it has a plan, its parent is killed (SIGKILL:
    # no cleanup of its own), and the child ends within seconds instead of searching on
    import shutil
    import signal
    import subprocess

    parent = subprocess.Popen([sys.executable, "-c", _PARENT], stdout=subprocess.PIPE,
                              text=True, env={**os.environ, "TMPDIR": str(tmp_path)})
    child, folder = None, None
    try:
        assert parent.stdout is not None
        pid, folder = parent.stdout.readline().split()
        child = int(pid)
        assert _alive(child)
        parent.kill()
        parent.wait(timeout=10)
        t0 = time.perf_counter()
        while _alive(child) and time.perf_counter() - t0 < 10:
            time.sleep(0.05)
        assert not _alive(child)
        # the folder the killed parent left is removed by the next start's sweep, and only it
        assert Path(folder).parent == tmp_path
        assert remove_stale_folders(tmp_path) == [Path(folder)] and not Path(folder).exists()
        folder = None
    finally:
        if parent.poll() is None:
            parent.kill()
        if child is not None and _alive(child):
            os.kill(child, signal.SIGKILL)
        if folder is not None:                 # (a failed assertion above: not removed)
            shutil.rmtree(folder, ignore_errors=True)


def _ended_pid() -> int:
    import subprocess

    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()                                  # (reaped: the id names no process now)
    return proc.pid


def test_stale_folders_are_removed_only_when_their_processes_ended(tmp_path: Path) -> None:
    dead, dead2, me, space = _ended_pid(), _ended_pid(), os.getpid(), _id_space()
    pids = {"stale": f"{dead} {dead2} {space}",
            "stale-before-the-child": f"{dead} {space}",
            "parent-alive": f"{me} {dead} {space}",
            "child-alive": f"{dead} {me} {space}",
            "alive-before-the-child": f"{me} {space}",
            "no-space": f"{dead} {dead2}",
            "not-pids": "not pids",
            "other-host": f"{dead} {dead2} elsewhere/pid:[1]",
            "not-private": f"{dead} {dead2} {space}",
            "no-pids": None}
    folders = {name: tmp_path / f"uavdecomp-bg-{name}" for name in pids}
    for name, folder in folders.items():
        folder.mkdir(mode=0o700)
        (folder / "request.pkl").write_bytes(b"x")
        text = pids[name]
        if text is not None:
            (folder / PIDS_FILE).write_text(text + "\n")
    folders["not-private"].chmod(0o755)
    linked = tmp_path / "uavdecomp-bg-linked"            # (pids a link: not read)
    linked.mkdir(mode=0o700)
    (linked / PIDS_FILE).symlink_to(folders["stale"] / PIDS_FILE)
    not_ours = tmp_path / "something-else"
    not_ours.mkdir(mode=0o700)
    (not_ours / PIDS_FILE).write_text(f"{dead} {dead2} {space}\n")
    stale = [folders["stale"], folders["stale-before-the-child"]]
    assert remove_stale_folders(tmp_path) == sorted(stale)
    assert not any(f.exists() for f in stale)
    assert all(f.exists() for f in folders.values() if f not in stale)
    assert linked.exists() and not_ours.exists()
    assert remove_stale_folders(tmp_path) == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc tells zombies")
def test_a_zombie_has_ended() -> None:
    import subprocess

    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    try:
        os.waitid(os.P_PID, proc.pid, os.WEXITED | os.WNOWAIT)   # (ended, not reaped)
        assert not _alive(proc.pid)
    finally:
        proc.wait()
    assert not _alive(proc.pid) and _alive(os.getpid())
