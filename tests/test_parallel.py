"""--workers: the plan and the validator's verdicts are the same for one process and for two.

The parallel stages (relation extraction's candidate pairs, the planner's tries of one
round, the up axes of ``--up auto``, the validator's steps) run in forked workers; these tests check that the workers really ran and
that nothing of the result (timings aside) depends on it, on a generated assembly of a few
dozen parts and on a built-in example.
"""

import os
import subprocess
import sys

from dataclasses import replace

import pytest

import glare
from glare import parallel
from glare.errors import InputError, WorkerError
from glare.generate import generate_assembly
from glare.io.plan_json import plan_to_dict
from glare.io.relations_json import relations_to_dict
from glare.parallel import WorkerPool, resolve_workers
from glare.pipeline import RunOptions, run
from glare.relations import extract_relations
from glare.verify import validate


@pytest.fixture
def pool_calls(monkeypatch):
    """The work handed to pools: ``[(stage, method, tasks)]``."""
    calls = []
    real = WorkerPool.submit

    def counted(self, method, tasks, keys=None):
        tasks = list(tasks)
        calls.append((self.stage, method, len(tasks)))
        return real(self, method, tasks, keys)

    monkeypatch.setattr(WorkerPool, "submit", counted)
    return calls


def _without_timings(plan) -> dict:
    data = plan_to_dict(plan)
    data.pop("timings")
    return data


def _report(report) -> dict:
    checks = dict(report.checks)
    checks["boolean"] = {k: v for k, v in checks["boolean"].items() if k != "seconds"}
    checks["rays"] = {k: v for k, v in checks["rays"].items() if k != "seconds"}
    return {"valid": report.valid, "failures": report.failures, "checked": report.checked,
            "unjudged": report.unjudged, "checks": checks}


@pytest.fixture(scope="module")
def bolted():
    gen = generate_assembly("bolted", 3, parts_min=20, parts_max=24)
    return gen.assembly(), gen.relations


def test_generated_plan_and_verdicts_equal_for_one_and_two_workers(bolted, pool_calls):
    assembly, relations = bolted
    assert len(assembly.parts) >= 20
    serial = run(assembly, RunOptions(groups=True, workers=1), relations=relations)
    assert pool_calls == []
    two = run(assembly, RunOptions(groups=True, workers=2), relations=relations)
    methods = {method for _, method, _ in pool_calls}
    assert {"attempt", "step", "judge_chunk"} <= methods, pool_calls
    assert serial.final.success and serial.valid
    assert _without_timings(two.plan) == _without_timings(serial.plan)
    assert _without_timings(two.final) == _without_timings(serial.final)
    assert _report(two.validation) == _report(serial.validation)


def test_extracted_relations_equal_for_one_and_two_workers(bolted, pool_calls):
    assembly, _ = bolted
    serial = extract_relations(assembly, workers=1)
    assert pool_calls == []
    two = extract_relations(assembly, workers=2)
    assert ("relation extraction", "match") in {c[:2] for c in pool_calls}
    assert len(serial) > 20 and serial.threaded
    assert relations_to_dict(two) == relations_to_dict(serial)


def test_a_wrong_plan_gets_the_same_failures_from_two_workers(bolted):
    assembly, relations = bolted
    plan = glare.plan(assembly, relations, workers=1)
    # Backwards: the parts leave through the ones that were in their way.
    wrong = replace(plan, steps=tuple(replace(s, index=i) for i, s in enumerate(reversed(plan.steps))))
    serial, two = validate(assembly, wrong, workers=1), validate(assembly, wrong, workers=2)
    assert not serial.valid and len(serial.failures) > 3
    assert _report(two) == _report(serial)


def test_example_plan_equal_for_one_and_two_workers(pool_calls):
    serial = run("example:bolted_plate", RunOptions(up="auto", workers=1))
    two = run("example:bolted_plate", RunOptions(up="auto", workers=2))
    assert {"_trial", "_nudges", "match"} <= {method for _, method, _ in pool_calls}
    assert relations_to_dict(two.relations) == relations_to_dict(serial.relations)
    assert two.up_choice == serial.up_choice
    assert _without_timings(two.final) == _without_timings(serial.final)
    assert _report(two.validation) == _report(serial.validation)


def test_workers_default_and_environment(monkeypatch):
    monkeypatch.delenv("GLARE_WORKERS", raising=False)
    assert resolve_workers(None) == len(os.sched_getaffinity(0))
    # A small assembly plans serially by default (forking costs more than it gains); asked
    # for, or by the environment, it gets its workers.
    assert resolve_workers(None, parts=parallel.SERIAL_BELOW_PARTS - 1) == 1
    assert resolve_workers(None, parts=parallel.SERIAL_BELOW_PARTS) == len(os.sched_getaffinity(0))
    assert resolve_workers(2, parts=3) == 2
    monkeypatch.setenv("GLARE_WORKERS", "2")
    assert resolve_workers(None, parts=3) == 2
    monkeypatch.setenv("GLARE_WORKERS", "1")
    assert resolve_workers(None) == 1
    assert resolve_workers(3) == 3
    for bad in ("0", "two", "-1"):
        monkeypatch.setenv("GLARE_WORKERS", bad)
        with pytest.raises(InputError, match="GLARE_WORKERS"):
            resolve_workers(None)
    for bad in (0, -2, 1.5, True):
        with pytest.raises(InputError, match="whole number"):
            resolve_workers(bad)


class _Target:
    def boom(self, x):
        if x == 2:
            raise InputError(f"bad task {x}")
        return x * 10

    def die(self, x):
        if x == 1:
            os._exit(7)
        return x

    def nested(self):
        return resolve_workers(None)


def test_pool_keeps_order_and_surfaces_errors():
    with WorkerPool(_Target(), 2, stage="testing") as pool:
        assert pool.map("boom", [(i,) for i in (1, 3, 4, 0)]) == [10, 30, 40, 0]
        assert pool.map("nested", [()]) == [1]  # no pool inside a worker
        with pytest.raises(InputError, match="bad task 2"):
            pool.map("boom", [(i,) for i in range(4)])
    with WorkerPool(_Target(), 2, stage="testing") as pool:
        with pytest.raises(WorkerError, match="worker process of testing died.*--workers 1"):
            pool.map("die", [(i,) for i in range(4)])
    assert not parallel._IN_WORKER


def test_cli_workers_flag_is_checked(tmp_path):
    env = {**os.environ, "GLARE_WORKERS": "zero"}
    out = subprocess.run([sys.executable, "-c", "import sys; from glare.cli import main; sys.exit(main())", "plan", "example:stack",
                          "-o", str(tmp_path / "p.json"), "--workers", "0"], capture_output=True, text=True, env=env)
    assert out.returncode == 2 and "--workers: expected a whole number >= 1" in out.stderr
    out = subprocess.run([sys.executable, "-c", "import sys; from glare.cli import main; sys.exit(main())", "plan", "example:stack",
                          "-o", str(tmp_path / "p.json")], capture_output=True, text=True, env=env)
    assert out.returncode != 0 and "GLARE_WORKERS must be a whole number" in out.stdout + out.stderr


def test_workers_exit_when_their_parent_is_killed(tmp_path):
    # A parent killed mid-task (Ctrl-C twice, the OOM killer, a bench's timeout) leaves no
    # worker behind: each reads the end of its pipe and exits.
    code = ("import os, sys, time\n"
            "from glare.parallel import WorkerPool\n"
            "class T:\n"
            "    def nap(self, s):\n"
            "        time.sleep(s)\n"
            "pool = WorkerPool(T(), 2, stage='testing')\n"
            "print(' '.join(str(p.pid) for p in pool._procs), flush=True)\n"
            "pool.map('nap', [(0.5,), (0.5,)])\n"
            "time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    pids = [int(p) for p in proc.stdout.readline().split()]
    import signal
    import time

    time.sleep(1.0)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10.0
    alive = pids
    while alive and time.monotonic() < deadline:
        time.sleep(0.1)
        alive = [p for p in pids if _running(p)]
    assert not alive, f"workers {alive} outlived their parent"


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False
