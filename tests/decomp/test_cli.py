"""The command line: exit codes, one-line errors, JSON output."""

from __future__ import annotations

import json
import logging
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import instances
from decomp.cli import main
from instances.io import DATA_DIR

from ..tiny import instance_doc, plan_doc


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def hover(tmp_path: Path) -> tuple[Path, Path]:
    """The tiny-hover instance and its hand-optimal plan as files."""
    doc = instance_doc("tiny-hover")
    ipath = tmp_path / "hover.json"
    ipath.write_text(json.dumps(doc))
    inst = instances.parse(doc)
    ppath = tmp_path / "hover.plan.json"
    ppath.write_text(json.dumps(plan_doc("tiny-hover", 1, inst.content_hash)))
    return ipath, ppath


def test_console_script_runs() -> None:
    exe = shutil.which("uavdecomp")
    cmd = [exe] if exe else [sys.executable, "-m", "decomp"]
    res = subprocess.run([*cmd, "info", "sf-micro"], capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr
    assert instances.load("sf-micro").content_hash in res.stdout


def test_info_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["info", "sf-large", "--json"], capsys)
    s = json.loads(out)
    assert code == 0
    assert (s["locations"], s["zones"], s["deliveries"], s["epochs"], s["default_uavs"]) == (
        40, 50, 20, 20, 10)


def test_generate_reproduces_bundled_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                          ) -> None:
    out = tmp_path / "small.json"
    code, _, _ = _run(["generate", "--size", "small", "-o", str(out)], capsys)
    assert code == 0
    assert out.read_bytes() == (DATA_DIR / "sf-small.json").read_bytes()


def test_check_feasible_and_json(hover: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
                                 ) -> None:
    ipath, ppath = hover
    code, out, _ = _run(["check", str(ipath), str(ppath), "--json"], capsys)
    r = json.loads(out)
    assert code == 0
    assert r["feasible"] is True and r["violations"] == []
    assert r["objective"] == pytest.approx(0.5005)
    assert r["theta"] == pytest.approx(0.5)
    assert r["sigma_bar"]["coverage"] == pytest.approx(0.5)
    assert r["phi"]["coverage"] == pytest.approx(0.5)


def test_check_infeasible_exits_1(hover: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
                                  ) -> None:
    ipath, ppath = hover
    doc = json.loads(ppath.read_text())
    doc["service"][0]["value"] = 1.5  # over the need and the radio's time
    ppath.write_text(json.dumps(doc))
    code, out, _ = _run(["check", str(ipath), str(ppath), "--json"], capsys)
    r = json.loads(out)
    assert code == 1 and r["feasible"] is False
    assert {v["constraint"] for v in r["violations"]} >= {"9", "10"}


def test_check_bundled_example_plan(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["check", "sf-small", "sf-small.plan", "--json"], capsys)
    assert code == 0, out
    assert json.loads(out)["feasible"] is True


@pytest.mark.parametrize(
    ("mutate", "words"),
    [
        (lambda d: d["fleet"].__setitem__("capacity", -1), "fleet.capacity"),
        (lambda d: d["depots"].__setitem__(0, "nowhere"), "depots[0]: unknown location"),
        (lambda d: d["links"].__setitem__("ground", [1.0]), "links.ground: expected 3 values"),
    ],
)
def test_bad_instance_exits_2_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                            mutate: object, words: str) -> None:
    doc = instance_doc("tiny-hover")
    mutate(doc)  # type: ignore[operator]
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc))
    code, out, err = _run(["info", str(p)], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and words in err and "Traceback" not in err


def test_bad_plan_exits_2(hover: tuple[Path, Path], tmp_path: Path,
                          capsys: pytest.CaptureFixture[str]) -> None:
    ipath, ppath = hover
    doc = json.loads(ppath.read_text())
    doc["instance"]["hash"] = "0" * 16
    bad = tmp_path / "other.plan.json"
    bad.write_text(json.dumps(doc))
    code, _, err = _run(["check", str(ipath), str(bad)], capsys)
    assert code == 2 and "instance.hash" in err and err.count("\n") == 1
    doc = json.loads(ppath.read_text())
    doc["uavs"][0]["sorties"][0]["path"] = ["A"]
    bad.write_text(json.dumps(doc))
    code, _, err = _run(["check", str(ipath), str(bad)], capsys)
    assert code == 2 and "uavs[0].sorties[0].path" in err
    code, _, err = _run(["check", str(ipath), str(tmp_path / "missing.json")], capsys)
    assert code == 2 and "cannot read" in err


def test_bad_options_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert _run(["info", "sf-nowhere"], capsys)[0] == 2
    code, _, err = _run(["generate", "--size", "small", "--zones", "5", "-o",
                         str(tmp_path / "x.json")], capsys)
    assert code == 2 and "--size custom" in err
    with pytest.raises(SystemExit) as exc:
        main(["generate", "--size", "huge", "-o", "x.json"])
    assert exc.value.code == 2
    code, _, err = _run(["solve", "sf-micro", "--uavs", "0"], capsys)
    assert code == 2 and "--uavs" in err


def test_solve_greedy_writes_result_and_plan(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                             ) -> None:
    res, plan = tmp_path / "r.json", tmp_path / "p.json"
    code, _, _ = _run(["solve", "sf-micro", "--method", "greedy", "-o", str(res), "--plan",
                       str(plan)], capsys)
    r = json.loads(res.read_text())
    assert code == 0 and r["status"] == "feasible"
    for key in ("status", "objective", "theta", "bound", "gap", "wall_time_s", "sigma_bar", "phi",
                "method", "uavs", "instance_hash"):
        assert key in r
    assert r["uavs"] == 3 and r["instance_hash"] == instances.load("sf-micro").content_hash
    code, out, _ = _run(["check", "sf-micro", str(plan), "--json"], capsys)
    assert code == 0 and json.loads(out)["objective"] == pytest.approx(r["objective"], abs=1e-12)


def test_solve_compact_tiny(hover: tuple[Path, Path], tmp_path: Path,
                            capsys: pytest.CaptureFixture[str]) -> None:
    ipath, _ = hover
    res, plan = tmp_path / "r.json", tmp_path / "p.json"
    code, out, err = _run(["solve", str(ipath), "--method", "compact", "--uavs", "1", "-o",
                           str(res), "--plan", str(plan)], capsys)
    r = json.loads(res.read_text())
    assert code == 0 and r["status"] == "optimal" and r["method"] == "compact"
    assert r["objective"] == pytest.approx(0.5005, abs=1e-6)
    assert r["bound"] == pytest.approx(0.5005, abs=1e-6) and r["gap"] == pytest.approx(0, abs=1e-6)
    assert "compact MILP on tiny-hover" in err
    code, out, _ = _run(["check", str(ipath), str(plan), "--json"], capsys)
    assert code == 0 and json.loads(out)["objective"] == pytest.approx(0.5005, abs=1e-6)


def test_solve_compact_fixed_and_bad_flags(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(["solve", "sf-micro", "--method", "compact", "--classes", "radio=3"],
                        capsys)
    assert code == 2 and "only the fixed policy" in err
    code, _, err = _run(["solve", "sf-micro", "--method", "compact", "--policy", "fixed",
                         "--classes", "radio=2"], capsys)
    assert code == 2 and "sum to 2, but the fleet has 3" in err
    code, _, err = _run(["solve", "sf-micro", "--method", "compact", "--time-limit", "-1"],
                        capsys)
    assert code == 2 and "--time-limit" in err


def test_model_export(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lp, dec = tmp_path / "m.lp", tmp_path / "m.dec"
    code, out, _ = _run(["model", "sf-micro", "--uavs", "2", "-o", str(lp), "--dec", str(dec)],
                        capsys)
    assert code == 0 and "2 blocks" in out
    assert "c06_load(0," in lp.read_text() and "NBLOCKS\n2\n" in dec.read_text()
    code, _, err = _run(["model", "sf-micro", "-o", str(tmp_path / "m.txt")], capsys)
    assert code == 2 and "suffix must be one of" in err


def test_unwritable_output_and_bad_plan_types(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(["generate", "--size", "micro", "-o", str(tmp_path / "no" / "x.json")],
                        capsys)
    assert code == 2 and "cannot write" in err and err.count("\n") == 1
    doc = json.loads((DATA_DIR / "sf-small.plan.json").read_text())
    doc["uavs"][0]["sorties"][0]["equipment"] = 3
    bad = tmp_path / "p.json"
    bad.write_text(json.dumps(doc))
    code, _, err = _run(["check", "sf-small", str(bad)], capsys)
    assert code == 2 and "uavs[0].sorties[0].equipment: expected a list" in err
    code, _, err = _run(["solve", "sf-micro", "--method", "compact", "--node-limit", "-5"],
                        capsys)
    assert code == 2 and "--node-limit" in err


def test_solve_cg_is_the_default_and_proves_the_tiny_optimum(
        hover: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ipath, _ = hover
    res, plan, stats = tmp_path / "r.json", tmp_path / "p.json", tmp_path / "s.csv"
    code, out, err = _run(["solve", str(ipath), "--uavs", "1", "-o", str(res), "--plan",
                           str(plan), "--stats", str(stats)], capsys)
    r = json.loads(res.read_text())
    assert code == 0 and r["method"] == "cg" and r["status"] == "optimal"
    assert r["objective"] == pytest.approx(0.5005, abs=1e-6)
    assert r["bound"] == pytest.approx(0.5005, abs=1e-6) and r["gap"] == pytest.approx(0, abs=1e-6)
    assert r["cg"]["lp_converged"] and "branch-and-price" in r["message"]
    assert r["cg"]["incumbents"][-1]["objective"] == pytest.approx(r["objective"], abs=1e-12)
    assert "column generation on tiny-hover" in err and " it " in err
    assert stats.read_text().startswith("iteration,phase,columns")
    code, out, _ = _run(["check", str(ipath), str(plan), "--json"], capsys)
    assert code == 0 and json.loads(out)["objective"] == pytest.approx(0.5005, abs=1e-6)
    # same keys as the other methods
    greedy = tmp_path / "g.json"
    _run(["solve", str(ipath), "--uavs", "1", "--method", "greedy", "-o", str(greedy)], capsys)
    assert set(json.loads(greedy.read_text())) <= set(r)


def test_solve_cg_bad_input_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(["solve", "sf-micro", "--policy", "fixed", "--classes", "radio=1"],
                        capsys)
    assert code == 2 and "sum to 1, but the fleet has 3" in err
    code, _, err = _run(["solve", "sf-micro", "--max-iterations", "0"], capsys)
    assert code == 2 and "--max-iterations" in err
    code, _, err = _run(["solve", "sf-micro", "--beta", "1"], capsys)
    assert code == 2 and "--beta" in err
    code, _, err = _run(["solve", "sf-micro", "--warm-start", "sf-small.plan"], capsys)
    assert code == 2


def test_solve_heuristic_with_bound(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, plan = tmp_path / "r.json", tmp_path / "p.json"
    code, text, _ = _run(["solve", "sf-micro", "--method", "heuristic", "--uavs", "3",
                          "--setting", "save-time", "--bound", "-q", "-o", str(out),
                          "--plan", str(plan)], capsys)
    assert code == 0, text
    r = json.loads(out.read_text())
    assert r["status"] == "feasible" and r["method"] == "heuristic" and r["policy"] == "full"
    assert r["heuristic"]["setting"] == "save-time" and r["heuristic"]["alpha1"] == 0.0
    assert r["bound"] >= r["objective"] and 0.0 <= r["gap"] <= 1.0
    assert r["check"]["feasible"] and json.loads(plan.read_text())["method"] == "heuristic"
    assert code == main(["check", "sf-micro", str(plan)])


@pytest.mark.parametrize("args, field", [
    (["--method", "heuristic", "--alpha1", "0.8", "--alpha2", "0.4"], "--alpha1"),
    (["--method", "heuristic", "--setting", "save-time", "--alpha1", "0.5"], "--setting"),
    (["--method", "heuristic", "--policy", "fixed"], "--policy"),
    (["--method", "cg", "--setting", "save-time"], "--setting"),
    (["--method", "greedy", "--bound"], "--bound"),
])
def test_heuristic_options_are_checked(args: list[str], field: str,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(["solve", "sf-micro", *args], capsys)
    assert code == 2 and field in err and len(err.strip().splitlines()) == 1


def test_heuristic_without_a_plan_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    code, text, _ = _run(["solve", "sf-large", "--method", "heuristic", "--uavs", "4", "-q"],
                         capsys)
    assert code == 1 and "no_plan" in text and "proven impossible" in text


def test_generate_with_the_rotorcraft_model(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    params = tmp_path / "rotor.json"
    params.write_text(json.dumps({"disc_area": 1.2, "rotor_radius": 0.3}))
    out = tmp_path / "m.json"
    code, _, err = _run(["generate", "--size", "micro", "--energy", "rotorcraft",
                         "--energy-params", str(params), "-o", str(out)], capsys)
    assert code == 0, err
    inst = instances.load(out)
    assert inst.energy_model["model"] == "rotorcraft"
    assert inst.energy_model["parameters"]["disc_area"] == 1.2
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"disc": 1.0}))
    for args, field in ((["--energy", "rotorcraft", "--energy-params", str(bad)], "disc"),
                        (["--energy-params", str(params)], "--energy-params"),
                        (["--energy", "rotorcraft", "--energy-params", str(tmp_path / "no")],
                         "cannot read")):
        code, _, err = _run(["generate", "--size", "micro", *args, "-o", str(out)], capsys)
        assert code == 2 and field in err and len(err.strip().splitlines()) == 1


def test_check_reports_the_rotorcraft_energy(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["check", "sf-small", "sf-small.plan", "--energy", "rotorcraft",
                         "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["feasible"]          # the tables accept it
    rows = doc["energy_report"]["sorties"]
    assert rows and any(not r["flyable"] for r in rows)
    assert all(r["margin_wh"] == pytest.approx(200.0 - r["exact_wh"]) for r in rows)
    code, _, err = _run(["check", "sf-small", "sf-small.plan", "--energy-params", "x.json"],
                        capsys)
    assert code == 2 and "--energy-params" in err


def test_solve_cg_branching_switch_and_node_limit(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # tiny-split: the root gap that only the tree closes (tests/decomp/test_branching.py)
    from tests.decomp.test_branching import J_SPLIT, _split_doc

    ipath = tmp_path / "split.json"
    ipath.write_text(json.dumps(_split_doc()))
    out = {}
    for flag in ("--no-branching", None):
        res = tmp_path / f"r{flag}.json"
        code, _, _ = _run(["solve", str(ipath), "--uavs", "1", "-o", str(res), "-q"]
                          + ([flag] if flag else []), capsys)
        assert code == 0
        out[flag] = json.loads(res.read_text())
    assert out["--no-branching"]["status"] == "feasible"
    assert "bp_nodes" not in out["--no-branching"]["cg"]["counts"]
    assert out[None]["status"] == "optimal"
    assert out[None]["objective"] == pytest.approx(J_SPLIT, abs=1e-9)
    assert out[None]["cg"]["counts"]["bp_nodes"] >= 3
    # the result's and the summary line's node count are the tree's
    assert out[None]["nodes"] == out[None]["cg"]["counts"]["bp_nodes"]
    assert out["--no-branching"]["nodes"] == 0
    code, _, err = _run(["solve", str(ipath), "--uavs", "1", "--node-limit", "-1"], capsys)
    assert code == 2 and "--node-limit" in err


def test_solve_cg_integer_relay_modes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # tiny-relay with 2 UAVs needs a relay (camera at A, radio at R): both integer masters find
    # the hand optimum, and a mode that does not exist is refused with exit code 2
    from tests.tiny import TINY, instance_doc

    ipath = tmp_path / "relay.json"
    ipath.write_text(json.dumps(instance_doc("tiny-relay")))
    for mode in ("optimistic", "exact"):
        res = tmp_path / f"{mode}.json"
        code, _, _ = _run(["solve", str(ipath), "--uavs", "2", "--integer-relay", mode,
                           "-o", str(res), "-q"], capsys)
        assert code == 0
        assert json.loads(res.read_text())["objective"] == pytest.approx(
            TINY["tiny-relay"][1][2][2], abs=1e-6)
    with pytest.raises(SystemExit) as exc:        # argparse's usage error
        main(["solve", str(ipath), "--integer-relay", "pessimistic"])
    assert exc.value.code == 2 and "--integer-relay" in capsys.readouterr().err


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the concurrent master needs two cores")
def test_solve_cg_no_concurrent_switch(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # tiny-relay with 2 UAVs: the root bound 0.33367 is above the start plan (J = 0), so a
    # concurrent integer master starts unless --no-concurrent; the optimum either way
    from tests.tiny import TINY, instance_doc

    ipath = tmp_path / "relay.json"
    ipath.write_text(json.dumps(instance_doc("tiny-relay")))
    for flag, ran in (("--no-concurrent", 0), (None, 1)):
        res = tmp_path / f"r{flag}.json"
        code, _, _ = _run(["solve", str(ipath), "--uavs", "2", "-o", str(res), "-q"]
                          + ([flag] if flag else []), capsys)
        assert code == 0
        doc = json.loads(res.read_text())
        assert doc["cg"]["counts"]["concurrent"] == ran
        assert doc["objective"] == pytest.approx(TINY["tiny-relay"][1][2][2], abs=1e-6)


def test_solve_cg_param_sets_any_option_and_wins_over_the_flags(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # tiny-split: only the tree closes its root gap, so branching=false leaves it feasible
    # (as --no-branching does) and branching=true after --no-branching proves the optimum
    from tests.decomp.test_branching import J_SPLIT, _split_doc

    ipath = tmp_path / "split.json"
    ipath.write_text(json.dumps(_split_doc()))
    out = {}
    for name, extra in (("off", ["--param", "branching=false"]),
                        ("on", ["--no-branching", "--param", "branching=true",
                                "--param", "bp_node_limit=none"])):
        res = tmp_path / f"{name}.json"
        code, _, _ = _run(["solve", str(ipath), "--uavs", "1", "-o", str(res), "-q", *extra],
                          capsys)
        assert code == 0
        out[name] = json.loads(res.read_text())
    assert out["off"]["status"] == "feasible" and "bp_nodes" not in out["off"]["cg"]["counts"]
    assert out["on"]["status"] == "optimal"
    assert out["on"]["objective"] == pytest.approx(J_SPLIT, abs=1e-9)
    for bad, said in ((["--param", "no_such=1"], "--param no_such: not an option"),
                      (["--param", "beta=2"], "--param: beta must be in [0, 1)"),
                      (["--param", "bp_min_nodes=many"], "--param bp_min_nodes: expected an "
                                                         "integer or none"),
                      (["--param", "beta"], "--param: expected FIELD=VALUE"),
                      (["--method", "greedy", "--param", "beta=0.1"],
                       "--param: only the cg method takes it")):
        code, _, err = _run(["solve", str(ipath), "--uavs", "1", "-q", *bad], capsys)
        assert code == 2 and said in err, err


@pytest.mark.parametrize("extra, concurrent, threads", [
    ([], True, None),
    (["--no-concurrent"], False, 1),
    # the concurrent master back on: the pricing threads go back to their default with it
    (["--no-concurrent", "--param", "concurrent=true"], True, None),
    (["--no-concurrent", "--param", "concurrent=true", "--param", "pricing_threads=1"], True, 1),
    (["--param", "pricing_threads=2"], True, 2),
])
def test_cg_params_no_concurrent_and_param_together(
        extra: list[str], concurrent: bool, threads: int | None) -> None:
    from decomp.cli import _cg_params, _parser

    p = _cg_params(_parser().parse_args(["solve", "sf-micro", *extra]))
    assert (p.concurrent, p.pricing_threads) == (concurrent, threads)


def test_cg_params_gap_is_the_integer_gap_unless_param_says_otherwise() -> None:
    from decomp.cli import _cg_params, _parser

    def gap(*extra: str) -> float | None:
        return _cg_params(_parser().parse_args(["solve", "sf-micro", *extra])).integer_gap

    assert gap() is None
    assert gap("--gap", "0.01") == 0.01
    assert gap("--gap", "0.01", "--param", "integer_gap=0.001") == 0.001
    assert gap("--param", "integer_gap=0.002") == 0.002


def test_the_log_goes_to_each_calls_stderr_and_main_leaves_no_handler(
        hover: tuple[Path, Path], capsys: pytest.CaptureFixture[str]) -> None:
    log = logging.getLogger("uavdecomp")
    before = (list(log.handlers), log.level)
    args = ["-v", "solve", str(hover[0]), "--uavs", "1", "--time-limit", "10"]
    code, _, err = _run(args, capsys)
    assert code == 0 and "cg " in err          # the progress lines, on this call's stderr
    assert (list(log.handlers), log.level) == before
    # a second call writes to its own stderr (the first call's capture is gone)
    code, _, err = _run(args, capsys)
    assert code == 0 and "cg " in err
    assert (list(log.handlers), log.level) == before
