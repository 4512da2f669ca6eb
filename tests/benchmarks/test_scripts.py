"""The benchmark scripts' own helpers: variant parsing, module constants, CSV rows."""

from __future__ import annotations

import csv
import importlib
import pickle
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import integer_replay  # noqa: E402
import iteration_times  # noqa: E402
import root_runs  # noqa: E402
import solve_variants  # noqa: E402

import instances  # noqa: E402
from formulations.check import check  # noqa: E402
from formulations.plan import load_plan  # noqa: E402
from tests.formulations.optima import SF_MICRO_OPTIMUM  # noqa: E402

SOLVE_MODULE = importlib.import_module("decomp.solve")


def test_a_variant_splits_into_solve_params_fields_and_module_constants() -> None:
    assert solve_variants.split_variant("base") == ({}, {})
    kwargs, consts = solve_variants.split_variant("lns_rounds=3, LNS_MIN_UAVS=4,RESUME_MIN_S=20")
    assert kwargs == {"lns_rounds": 3} and consts == {"LNS_MIN_UAVS": 4, "RESUME_MIN_S": 20.0}
    assert type(consts["LNS_MIN_UAVS"]) is int and type(consts["RESUME_MIN_S"]) is float
    assert solve_variants.split_variant("RESUME_MIN_S=5") == ({}, {"RESUME_MIN_S": 5.0})
    # another module's constant, by its module's name within decomp
    assert solve_variants.split_variant("lns.MIN_STEP_S=3") == (
        {}, {"lns.MIN_STEP_S": 3.0})


@pytest.mark.parametrize(("spec", "says"), [
    ("GAP_CLOSED=0.1", "GAP_CLOSED is not a numeric constant of decomp.solve"),  # imported
    ("CONCURRENT_PARAMS=1", "CONCURRENT_PARAMS is not a numeric constant"),      # a dict
    ("NO_SUCH=1", "NO_SUCH is not a numeric constant"),
    ("LNS_MIN_UAVS=2.5", "LNS_MIN_UAVS='2.5' is not an integer"),
    ("RESUME_MIN_S=soon", "RESUME_MIN_S='soon' is not a number"),
    ("no_such_field=1", "no_such_field"),
    ("lns.MIN_GAIN=x", "lns.MIN_GAIN='x' is not a number"),
    ("lns.LIFT=1", "LIFT is not a numeric constant of decomp.lns"),
    ("nowhere.X=1", "decomp.nowhere is not a module"),
])
def test_a_bad_variant_names_its_part(spec: str, says: str) -> None:
    with pytest.raises(ValueError, match=f"variant '{spec}'") as err:
        solve_variants.split_variant(spec)
    assert says in str(err.value)


def test_parse_variant_refuses_constants_its_callers_would_not_set() -> None:
    assert solve_variants.parse_variant("lns_rounds=2") == {"lns_rounds": 2}
    with pytest.raises(ValueError, match="RESUME_MIN_S"):
        solve_variants.parse_variant("lns_rounds=2,RESUME_MIN_S=20")


def test_constants_are_set_inside_the_block_and_restored_after_it() -> None:
    before = SOLVE_MODULE.RESUME_MIN_S
    with solve_variants.constants({"RESUME_MIN_S": before + 7.0}):
        assert SOLVE_MODULE.RESUME_MIN_S == before + 7.0
    assert SOLVE_MODULE.RESUME_MIN_S == before
    with pytest.raises(RuntimeError), solve_variants.constants({"RESUME_MIN_S": 1.0}):
        raise RuntimeError("a solve failed")
    assert SOLVE_MODULE.RESUME_MIN_S == before
    lns = importlib.import_module("decomp.lns")
    # a constant decomp.solve imports from decomp.lns is set in both, and restored in both
    search = lns.MIN_SEARCH_S
    with solve_variants.constants({"lns.MIN_SEARCH_S": search + 1.0}):
        assert lns.MIN_SEARCH_S == SOLVE_MODULE.MIN_SEARCH_S == search + 1.0
    assert lns.MIN_SEARCH_S == SOLVE_MODULE.MIN_SEARCH_S == search
    short = lns.MIN_STEP_S
    with solve_variants.constants({"lns.MIN_STEP_S": short + 2.0, "RESUME_MIN_S": 3.0}):
        assert lns.MIN_STEP_S == short + 2.0 and SOLVE_MODULE.RESUME_MIN_S == 3.0
    assert lns.MIN_STEP_S == short and SOLVE_MODULE.RESUME_MIN_S == before


def test_append_row_writes_one_header_and_refuses_other_columns(tmp_path: Path) -> None:
    out = tmp_path / "sub" / "runs.csv"
    root_runs.append_row(out, {"a": 1, "b": 2})
    root_runs.append_row(out, {"a": 3, "b": 4})
    assert out.read_text().splitlines() == ["a,b", "1,2", "3,4"]
    with pytest.raises(ValueError, match=r"its columns \(a, b\) are not this row's \(a, c\)"):
        root_runs.append_row(out, {"a": 5, "c": 6})
    with pytest.raises(ValueError):
        root_runs.append_row(out, {"b": 5, "a": 6})           # the order matters too
    assert out.read_text().splitlines() == ["a,b", "1,2", "3,4"]


def test_an_integer_replay_variant_sets_scip_parameters_and_repair_arguments() -> None:
    captured = {"time_limit": 100.0, "rounding": 0.2, "params": {"limits/nodes": 5}}
    twin_before = dict(SOLVE_MODULE.TWIN_PARAMS)
    assert integer_replay.parse_variant("base", captured) == captured
    twin = integer_replay.parse_variant("twin, randomization/randomseedshift=2", captured)
    assert twin["params"] == {"limits/nodes": 5, **SOLVE_MODULE.TWIN_PARAMS,
                              "randomization/randomseedshift": 2}
    other = integer_replay.parse_variant(
        "base,rounding=None,aggressive_heuristics=false,time_limit=30", captured)
    assert other == {"time_limit": 30, "rounding": None, "params": {"limits/nodes": 5},
                     "aggressive_heuristics": False}
    assert captured == {"time_limit": 100.0, "rounding": 0.2, "params": {"limits/nodes": 5}}
    assert SOLVE_MODULE.TWIN_PARAMS == twin_before
    assert integer_replay.parse_variant("base", {})["params"] is None
    assert integer_replay.parse_variant("base,floor=0.02:0.1", {})["floor"] == (0.02, 0.1)
    assert integer_replay.parse_variant("base,floor=None", {"floor": (1, 1)})["floor"] is None


@pytest.mark.parametrize(("spec", "says"), [
    ("best", "starts with 'base' or 'twin', not 'best'"),
    ("base,rounding", "'rounding' is not NAME=VALUE"),
    ("twin,hint=1", "'hint' is neither a SCIP parameter"),
    ("twin,aggressive_heuristics=flase", "aggressive_heuristics='flase' is not a bool"),
    ("base,rounding=abc", "rounding='abc' is not a number or None"),
    ("base,rounding_max_free=1.5", "rounding_max_free='1.5' is not a int"),
    ("base,time_limit=None", "time_limit='None' is not a number"),
    ("base,floor=0.02", "floor='0.02' is not LEVEL:WEIGHT"),
    ("base,floor=0.02:x", "floor='0.02:x' is not LEVEL:WEIGHT"),
    ("base,floor=-1:0.1", "floor='-1:0.1' is not LEVEL:WEIGHT"),
    ("base,floor=nan:0.1", "floor='nan:0.1' is not LEVEL:WEIGHT"),
])
def test_a_bad_integer_replay_variant_names_its_part(spec: str, says: str) -> None:
    with pytest.raises(ValueError, match=f"variant '{spec}'") as err:
        integer_replay.parse_variant(spec, {})
    assert says in str(err.value)


def test_an_integer_master_captured_from_a_solve_replays_to_a_checked_plan(
        tmp_path: Path) -> None:
    # sf-micro with 2 UAVs: the solve is stopped at its integer master, whose input replays
    # under the in-process and the twin's parameters to plans the checker accepts, no better
    # than the compact optimum
    out = tmp_path / "micro2.pkl"
    saved = integer_replay.capture("sf-micro", 2, 20.0, out)
    assert out.exists() and saved["uavs"] == 2 and saved["sorties"]
    assert 0 < saved["kwargs"]["time_limit"] <= 20.0
    assert "rounding_lp_paths" in saved["kwargs"] and "floor" not in saved["kwargs"]
    record = {**saved, "kwargs": {**saved["kwargs"], "time_limit": 5.0}}
    rows = [integer_replay.replay(record, spec, 0) for spec in ("base", "twin")]
    for row in rows:
        assert row["J"] != ""
        assert 0.0 <= float(str(row["J"])) <= SF_MICRO_OPTIMUM[2] + 1e-6
        assert row["limit_s"] == 5.0
    csv_out = tmp_path / "replay.csv"
    plans = tmp_path / "plans"
    plans.mkdir()
    assert integer_replay.main(["replay", str(out), "--variant", "base,time_limit=3",
                                "--out", str(csv_out), "--plans", str(plans)]) == 0
    assert len(csv_out.read_text().splitlines()) == 2
    # the saved plan is the row's: checked, with the row's J
    inst = instances.load("sf-micro")
    saved_plan = load_plan(plans / "1-0.plan.json", inst)
    rep = check(inst, saved_plan)
    (row,) = csv.DictReader(csv_out.open())
    assert rep.feasible and rep.objective == pytest.approx(float(row["J"]), abs=1e-6)
    assert integer_replay.main(["replay", str(out), "--variant", "bad"]) == 2
    assert integer_replay.main(["replay", str(out), "--variant", "base",
                                "--plans", str(tmp_path / "none")]) == 2


@pytest.mark.parametrize(("content", "says"), [
    (None, "cannot read"),                        # no file
    (b"", "cannot read"),                         # empty
    (pickle.dumps([1, 2]), "is not a record of integer_replay.py capture"),
    (pickle.dumps({"instance": "sf-micro"}), "is not a record"),
])
def test_a_bad_integer_replay_input_is_one_message_and_exit_code_2(
        tmp_path: Path, content: bytes | None, says: str,
        capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "in.pkl"
    if content is not None:
        path.write_bytes(content)
    assert integer_replay.main(["replay", str(path), "--variant", "base"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("integer_replay: ") and says in err and len(err.splitlines()) == 1


def test_alternating_rounds_alternate_the_specs_and_keep_each_rows_j(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    calls: list[tuple[str, int]] = []

    def run(spec: str, r: int) -> dict[str, object]:
        calls.append((spec, r))
        return {"variant": spec, "J": "" if spec == "b" and r == 0 else 0.5 + r}

    out = tmp_path / "rows.csv"
    js = root_runs.alternating_rounds(["a", "b"], 2, run, out)
    assert calls == [("a", 0), ("b", 0), ("a", 1), ("b", 1)]
    assert js == {"a": [0.5, 1.5], "b": [1.5]}
    assert out.read_text().splitlines() == ["variant,J", "a,0.5", "b,", "a,1.5", "b,1.5"]
    assert capsys.readouterr().out.splitlines()[0] == "variant a, J 0.5"


def test_fix_and_reprice_from_a_plan_writes_its_row_and_its_trace(tmp_path: Path) -> None:
    # sf-micro with 2 UAVs from the constructive plan, 3 s: the row's J is the trace's last
    # value, the trace starts at the start plan's J and only rises, and no J passes the optimum
    import lns_from_plan

    from formulations.greedy import greedy_plan

    inst = instances.load("sf-micro")
    start = greedy_plan(inst, 2)
    plan_path = tmp_path / "start.plan.json"
    start.save(inst, plan_path)
    out, trace = tmp_path / "rows.csv", tmp_path / "trace.csv"
    assert lns_from_plan.main(["--instance", "sf-micro", "--uavs", "2", "--plan", str(plan_path),
                               "--time", "3", "--variant", "order=fewest_dependents",
                               "--out", str(out), "--trace", str(trace)]) == 0
    (row,) = csv.DictReader(out.open())
    points = list(csv.DictReader(trace.open()))
    js = [float(p["J"]) for p in points]
    assert float(points[0]["seconds"]) == 0.0
    assert js[0] == pytest.approx(check(inst, start).objective, abs=1e-6)
    assert js == sorted(js) and js[-1] == pytest.approx(float(row["J"]), abs=1e-6)
    assert float(row["J"]) <= SF_MICRO_OPTIMUM[2] + 1e-6
    assert {p["variant"] for p in points} == {"order=fewest_dependents"}
    with pytest.raises(ValueError, match="order=reverse"):
        lns_from_plan.parse_variant("order=reverse")


def test_a_solve_writes_its_statistics_under_the_variants_file_name(tmp_path: Path) -> None:
    assert solve_variants.stats_name("base") == "base"
    assert solve_variants.stats_name(" lns_order=fewest_dependents, RESUME_MIN_S=2.5") == \
        "lns_order=fewest_dependents__RESUME_MIN_S=2.5"
    inst = instances.load("sf-micro")
    row = solve_variants.run(inst, 2, 8.0, "lns_rounds=0", {"lns_rounds": 0}, 1, None, tmp_path,
                             policy="full")
    assert row["policy"] == "full" and row["J"] != ""
    (path,) = tmp_path.iterdir()
    assert path.name == "lns_rounds=0-r1.csv"
    with path.open() as f:
        rows = list(csv.DictReader(f))
    assert rows and {"phase", "lp_s", "pricing_s", "simplex_iterations"} <= rows[0].keys()
    assert sum(float(r["lp_s"]) for r in rows) <= float(str(row["total_s"]))


def test_a_stats_folder_that_is_not_one_is_exit_code_2(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    assert solve_variants.main(["--instance", "sf-micro", "--uavs", "2", "--time", "5",
                                "--variant", "base", "--stats", str(tmp_path / "no")]) == 2
    err = capsys.readouterr().err
    assert f"--stats {tmp_path / 'no'}: not a folder" in err and "Traceback" not in err


def test_phase_times_split_each_phase_into_lp_pricing_and_pauses(tmp_path: Path) -> None:
    import pandas as pd

    stats = pd.DataFrame({
        "iteration": [1, 2, 3, 4, 5, 6], "phase": ["root"] * 3 + ["lns"] * 3,
        "columns": [10, 20, 25, 30, 40, 41],
        "pricing": ["heuristic", "heuristic", "exact", "heuristic", "heuristic", "exact"],
        "time_s": [1.0, 2.0, 3.0, 10.0, 12.0, 12.6], "lp_s": [0.3, 0.3, 0.3, 0.1, 0.1, 0.1],
        "pricing_s": [0.2, 0.2, 0.4, 0.1, 0.1, 0.1],
        "simplex_iterations": [50, 30, 2, 8, 4, 1]})
    t = iteration_times.phase_times(stats).set_index("phase")
    assert list(t.index) == ["root", "lns"]
    assert t.loc["root", "iterations"] == 3 and t.loc["root", "span_s"] == 2.0
    assert t.loc["root", "lp_s"] == pytest.approx(0.9) and \
        t.loc["root", "pricing_s"] == pytest.approx(0.8)
    # root: pauses of 1 - 0.5 and 1 - 0.7 s, neither above 0.5 s
    assert t.loc["root", "outside_n"] == 0 and t.loc["root", "rest_s"] == pytest.approx(0.8)
    assert t.loc["root", "lp_ms"] == 300.0 and t.loc["root", "simplex"] == 40.0
    # lns: a pause of 2 - 0.2 s outside the iterations, then 0.6 - 0.2 s of rest
    assert t.loc["lns", "outside_n"] == 1 and t.loc["lns", "outside_s"] == pytest.approx(1.8)
    assert t.loc["lns", "rest_s"] == pytest.approx(0.4) and t.loc["lns", "pool"] == 41
    path = tmp_path / "base-r0.csv"
    stats.to_csv(path, index=False)
    out = tmp_path / "t" / "times.csv"
    assert iteration_times.main([str(path), "--out", str(out)]) == 0
    written = pd.read_csv(out)
    assert list(written["solve"]) == [f"{tmp_path.name}/base-r0"] * 2
    assert list(written["outside_s"]) == [0.0, 1.8]


def test_statistics_without_the_timing_columns_are_exit_code_2(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "old.csv"
    path.write_text("iteration,phase,columns,pricing,time_s\n1,root,3,exact,0.5\n")
    assert iteration_times.main([str(path)]) == 2
    err = capsys.readouterr().err
    assert "old.csv: no column lp_s, pricing_s, simplex_iterations" in err
    assert iteration_times.main([str(path), "--pause", "0"]) == 2
    assert "--pause 0.0: must be > 0" in capsys.readouterr().err
