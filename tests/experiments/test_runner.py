"""The experiment runner on a two-cell grid: table columns and rows, resume after a failure,
a process pool giving the local table, the figure."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from experiments.catalog import tasks
from experiments.figure import experiment_figure
from experiments.runner import run_tasks
from experiments.store import ResultStore
from experiments.tasks import COLUMNS, Task, run_task

GRID = [Task("grid", "sf-small", n, "heuristic", "full", s)
        for s in ("save-time", "privilege-coverage") for n in (6, 9)]
TIMING = ["wall_s"]


class Boom(RuntimeError):
    pass


def _failing_after(k: int) -> Any:
    calls = {"n": 0}

    def solve(t: Task) -> dict[str, Any]:
        calls["n"] += 1
        if calls["n"] > k:
            raise Boom("injected failure")
        return run_task(t)
    return solve


def _table(store: ResultStore) -> pd.DataFrame:
    return store.frame().drop(columns=TIMING)


def test_the_table_has_every_column_and_one_row_per_solve(tmp_path: Path) -> None:
    store = ResultStore(tmp_path / "a")
    assert run_tasks(GRID, store, progress=None) == 4
    df = store.frame()
    assert list(df.columns) == COLUMNS and len(df) == 4
    assert (df["status"] == "feasible").all() and df["feasible"].all()
    assert set(df["uavs"]) == {6, 9} and df["instance_hash"].nunique() == 1
    assert df["uavdecomp_version"].iloc[0] and df["pyscipopt_version"].iloc[0]
    pq, cs = store.write_tables("grid")
    assert pd.read_parquet(pq).shape == df.shape == pd.read_csv(cs).shape
    figs = experiment_figure(df, "grid", tmp_path / "a" / "grid")
    assert all(f.stat().st_size > 5000 for f in figs)


def test_resume_after_a_failure_loses_nothing(tmp_path: Path) -> None:
    clean = ResultStore(tmp_path / "clean")
    run_tasks(GRID, clean, progress=None)
    store = ResultStore(tmp_path / "b")
    with pytest.raises(Boom):
        run_tasks(GRID, store, progress=None, solve=_failing_after(2))
    assert len(store.frame()) == 2                      # the finished solves are kept
    assert run_tasks(GRID, store, resume=True, progress=None) == 2
    pd.testing.assert_frame_equal(_table(store), _table(clean))
    assert run_tasks(GRID, store, resume=True, progress=None) == 0


def test_a_process_pool_gives_the_same_table(tmp_path: Path) -> None:
    local, pool = ResultStore(tmp_path / "l"), ResultStore(tmp_path / "p")
    run_tasks(GRID, local, progress=None)
    run_tasks(GRID, pool, jobs=2, progress=None)
    pd.testing.assert_frame_equal(_table(pool), _table(local))


def test_catalog() -> None:
    hs = tasks("heuristic-settings")
    assert len(hs) == 3 * 11 and {t.uavs for t in hs} == set(range(5, 16))
    fvf = tasks("flexible-vs-fixed", fleets=[3, 4], work_limit=20)
    assert {(t.policy, t.variant) for t in fvf} == {("flexible", ""), ("fixed", ""),
                                                   ("flexible", "s_monitoring=0"),
                                                   ("fixed", "s_monitoring=0")}
    assert len(fvf) == 2 * 4 * 2 and {t.method for t in fvf} == {"cg", "compact"}
    assert all(t.work_limit == 20 and t.time_limit_s is None for t in fvf)
    assert len(tasks("heuristic-vs-optimum", seeds=2)) == 2 * 2 * 7
    with pytest.raises(ValueError, match="unknown experiment"):
        tasks("nope")


def test_experiment_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from decomp.cli import main

    args = ["experiment", "heuristic-settings", "--out", str(tmp_path), "--fleets", "9",
            "--jobs", "1"]
    assert main(args) == 0
    d = tmp_path / "heuristic-settings"
    for ext in ("parquet", "csv", "png", "svg"):
        assert (d / f"heuristic-settings.{ext}").stat().st_size > 0
    assert len(pd.read_parquet(d / "heuristic-settings.parquet")) == 3
    capsys.readouterr()
    assert main(args) == 2 and "--resume" in capsys.readouterr().err
    assert main([*args, "--resume"]) == 0
    assert len(pd.read_csv(d / "heuristic-settings.csv")) == 3
    assert main(["experiment", "heuristic-settings", "--fleets", "x"]) == 2


def test_a_dask_cluster_gives_the_same_table(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    local, dask = ResultStore(tmp_path / "l"), ResultStore(tmp_path / "d")
    # the heuristic runs under work limits only (the packing's node limit, the repair to
    # optimality), so its table does not depend on the machine or the worker
    run_tasks(GRID, local, progress=None)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            assert run_tasks(GRID, dask, scheduler=client, progress=None) == 4
    pd.testing.assert_frame_equal(_table(dask), _table(local))


def _concurrent_of(t: Task) -> dict[str, Any]:
    # a row that records what the runner passed (module level: the pool pickles it)
    row: dict[str, Any] = {c: None for c in COLUMNS}
    row.update(experiment=t.experiment, instance=t.instance, uavs=t.uavs, method=t.method,
               policy=t.policy, setting=t.setting, seed=t.seed, variant=t.variant,
               classes=t.classes, status="feasible" if t.concurrent else "no_plan")
    return row


@pytest.mark.parametrize(("jobs", "concurrent"), [(1, True), (2, False)])
def test_solves_side_by_side_run_without_the_concurrent_master(
        tmp_path: Path, jobs: int, concurrent: bool) -> None:
    store = ResultStore(tmp_path / f"j{jobs}")
    assert run_tasks(GRID[:2], store, jobs=jobs, progress=None, solve=_concurrent_of) == 2
    assert set(store.frame()["status"]) == {"feasible" if concurrent else "no_plan"}
