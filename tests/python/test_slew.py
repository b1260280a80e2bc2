"""The Python package against the command line's own answers (make python-test; CI runs it).

Figures: case B's optimum 3.0653 (README, docs/results.md; `slew pipeline` gives 3.06533);
the tolerance 1e-3 is the spread stage two's own tolerances allow between budgets."""

import json
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import slew

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASE_B = os.path.join(ROOT, "fixtures", "cases", "case_b.json")
SKY_5 = os.path.join(ROOT, "fixtures", "catalogue", "sky_5.json")
SLEW = os.environ.get("SLEW_BIN", os.path.join(ROOT, "target", "release", "slew"))


def case_b():
    with open(CASE_B) as f:
        return json.load(f)


def test_case_b_plans_to_its_optimum_and_flies():
    plan = slew.plan(CASE_B, iterations=300)
    assert plan.status == "converged" and plan.feasible and plan.verified
    assert abs(plan.tf - 3.0653) < 1e-3
    n = len(plan.t)
    assert plan.quaternion.shape == (n, 4) and plan.rates.shape == (n, 3)
    assert plan.torques.shape == (n, 3) and plan.sensor.shape == (n, 3)
    assert np.allclose(np.linalg.norm(plan.quaternion, axis=1), 1.0, atol=1e-6)
    t, torque = plan.command
    assert t.ndim == 1 and torque.shape == (len(t), 3)
    assert np.all(np.diff(t) >= 0) and abs(t[-1] - plan.tf) < 1e-9
    assert np.all(np.abs(torque) <= 1.0 + 1e-12)  # case B's torque limit is 1
    assert abs(np.max(np.abs(plan.hamiltonian + 1.0))) < 0.05
    assert plan.guess is not None and plan.guess.tf >= plan.tf - 1e-9
    d = plan.to_dict()
    assert d["tf"] == plan.tf and d["stage"] == "lgl"
    json.dumps(d, allow_nan=False)  # plain JSON, no NaN
    v = slew.verify(plan)
    assert v.verified and v.final_attitude_error_deg < v.target_deg


def test_the_same_plan_as_the_command_line(tmp_path):
    out = tmp_path / "pipeline"
    subprocess.run(
        [SLEW, "pipeline", CASE_B, "--iterations", "300", "--seed", "1", "--out-dir", str(out)],
        check=True,
        capture_output=True,
    )
    with open(out / "case_b" / "plan.json") as f:
        cli = json.load(f)
    plan = slew.plan(case_b(), iterations=300, seed=1)
    assert plan.tf == cli["tf"] and plan.status == cli["status"]
    assert plan["switch_times"] == cli["switch_times"]


def test_a_bad_scenario_raises_naming_the_field():
    bad = case_b()
    bad["keep_out"][1]["half_angle_deg"] = 95
    with pytest.raises(slew.ScenarioError) as e:
        slew.plan(bad)
    assert e.value.field == "keep_out[1].half_angle_deg" and e.value.exit_code == 2
    assert e.value.file == slew.DICT_FILE
    nan = case_b()
    nan["inertia"][2] = float("nan")
    with pytest.raises(slew.ScenarioError) as e:
        slew.plan(nan)
    assert e.value.field == "inertia[2]"
    with pytest.raises(slew.ScenarioError) as e:
        slew.plan(os.path.join(ROOT, "no", "such.json"))
    assert e.value.exit_code == 2
    with pytest.raises(slew.ScenarioError) as e:
        slew.plan(CASE_B, iterations=0)
    assert "iterations" in str(e.value)


def test_guess_then_refine_then_verify(tmp_path):
    g = slew.guess(CASE_B, iterations=200, seed=3)
    assert g.tf > 0 and g.quaternion.shape[1] == 4
    plan = slew.refine(CASE_B, g)
    assert plan.status == "converged" and plan.feasible
    path = tmp_path / "plan.json"
    plan.save(path)
    assert slew.verify(path).verified
    # Tampered with, the table no longer reaches the target: verify says so, no exception.
    d = plan.to_dict()
    d["command"]["torque"] = [[-u for u in row] for row in d["command"]["torque"]]
    assert not slew.verify(d).verified


def test_planning_releases_the_gil():
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.005)

    ticker = threading.Thread(target=tick)
    ticker.start()
    start = time.monotonic()
    slew.plan(CASE_B, iterations=300)
    elapsed = time.monotonic() - start
    done.set()
    ticker.join()
    # Held, the GIL would stop the ticker for the whole plan (one tick at most).
    assert elapsed > 0.05 and len(ticks) > 5


def rows(path):
    """A table's rows without the plan time (the one column that differs between runs)."""
    with open(path) as f:
        lines = f.read().splitlines()
    return [line.rsplit(",", 1)[0] for line in lines]


def test_a_dask_local_cluster_writes_the_command_lines_table(tmp_path):
    pytest.importorskip("distributed")
    from slew import table

    cli = tmp_path / "cli.csv"
    subprocess.run(
        [SLEW, "table", SKY_5, "--iterations", "100", "--out", str(cli), "--quiet"],
        check=True,
        capture_output=True,
    )
    assert len(rows(cli)) == 1 + 20
    dask = tmp_path / "dask.csv"
    assert table.main([SKY_5, "--local", "2", "--iterations", "100", "--out", str(dask), "--quiet"]) == 0
    assert rows(dask) == rows(cli)
    # Killed after five rows and part of a sixth, the run resumes: only the rest is planned.
    with open(cli) as f:
        lines = f.read().splitlines(keepends=True)
    cut = tmp_path / "cut.csv"
    with open(cut, "w") as f:
        f.write("".join(lines[:6]) + lines[6][:9])
    assert table.main([SKY_5, "--local", "2", "--iterations", "100", "--out", str(cut), "--quiet"]) == 0
    assert rows(cut) == rows(cli)
    assert open(cut).read().startswith("".join(lines[:6]))
