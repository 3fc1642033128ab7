"""Trials as Ray tasks (handsdk.sweeps): the same outcomes on 1 and 2 workers, and a stopped sweep
resumed without running its finished trials again."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from handsdk.demonstrations.run import CollectRun, collect
from handsdk.evaluation import protocols
from handsdk.evaluation.protocols import EvalConfig, evaluate
from handsdk.evaluation.report import outcome_record
from handsdk.interfaces.errors import ConfigurationError
from handsdk.skills.base import PUSH
from handsdk.sweeps import SweepCodec, SweepError, SweepOptions, run_sweep

ray = pytest.importorskip("ray")
ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers cannot import a test module

CONFIG = EvalConfig(tasks=(PUSH,), objects=("sphere_40",), trials=3, half_width=0.006, seed=4)
SQUARES: SweepCodec[int, int] = SweepCodec(key=str, encode=lambda r: r, decode=int)


@pytest.fixture(scope="module", autouse=True)
def ray_pool() -> Iterator[None]:
    """One local pool of two workers for the module (a sweep uses a running one and leaves it up)."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _records(workers: int, resume_file: Path | None = None) -> list[dict[str, object]]:
    results = evaluate([protocols.interpolation_controller()], CONFIG, quiet=True,
                       sweep=SweepOptions(workers=workers, resume_file=resume_file))
    return [outcome_record(o) for o in results.outcomes]


def test_one_and_two_ray_workers_give_the_same_outcomes(tmp_path: Path) -> None:
    alone = _records(1)
    pooled = _records(2, tmp_path / "trials.jsonl")
    assert pooled == alone
    assert len({json.dumps(r["offset"]) for r in alone}) == CONFIG.trials  # different trials, not one thrice
    kept = [json.loads(line) for line in (tmp_path / "trials.jsonl").read_text().splitlines()]
    assert sorted(k["result"]["extra"]["seed"] for k in kept) == sorted(r["extra"]["seed"] for r in alone)


def test_a_resumed_evaluation_runs_only_the_unfinished_trials(tmp_path: Path) -> None:
    log = tmp_path / "trials.jsonl"
    full = _records(1, log)
    lines = log.read_text().splitlines()
    log.write_text(lines[0] + "\n" + lines[1][: len(lines[1]) // 2])  # stopped while writing the second
    ran: list[object] = []
    again = evaluate([protocols.interpolation_controller()], CONFIG, quiet=True, on_outcome=ran.append,
                     sweep=SweepOptions(resume_file=log))
    assert [outcome_record(o) for o in again.outcomes] == full
    assert len(log.read_text().splitlines()) == 1 + 1 + 2  # the kept line, the cut one, two run again
    assert len(ran) == 3  # the resumed one is reported too


def _square(n: int) -> int:
    return n * n


def _fail_on_two(n: int) -> int:
    if n == 2:
        raise ZeroDivisionError("two")
    return n


def _bad_setting(n: int) -> int:
    raise ConfigurationError(f"setting {n}")


def test_ray_keeps_the_trials_order_and_names_a_failed_trial(tmp_path: Path) -> None:
    options = SweepOptions(workers=2)
    assert run_sweep(list(range(6)), _square, SQUARES, options, quiet=True) == [n * n for n in range(6)]
    with pytest.raises(SweepError, match="trial 2 failed.*two"):
        run_sweep([1, 2, 3], _fail_on_two, SQUARES, options, quiet=True)
    with pytest.raises(ConfigurationError, match="setting"):  # a handsdk error stays itself
        run_sweep([1], _bad_setting, SQUARES, options, quiet=True)


def test_a_fresh_start_discards_the_file_and_keys_must_be_unique(tmp_path: Path) -> None:
    log = tmp_path / "t.jsonl"
    run_sweep([1, 2], _square, SQUARES, SweepOptions(resume_file=log), quiet=True)
    calls: list[int] = []
    run_sweep([1, 2], lambda n: calls.append(n) or n, SQUARES, SweepOptions(resume_file=log, resume=False),
              quiet=True)
    assert calls == [1, 2]
    with pytest.raises(ConfigurationError, match="share a key"):
        run_sweep([1, 1], _square, SQUARES, quiet=True)


def test_without_ray_a_pooled_sweep_names_its_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # as if not installed: importing it fails
    assert run_sweep([1, 2], _square, SQUARES, SweepOptions(workers=1), quiet=True) == [1, 4]  # no Ray needed
    with pytest.raises(ConfigurationError, match=r"handsdk\[scale\]"):
        run_sweep([1, 2], _square, SQUARES, SweepOptions(workers=2), quiet=True)


def test_collect_runs_its_tasks_on_workers_and_resumes_finished_ones(tmp_path: Path) -> None:
    def run(out: Path, workers: int, resume: bool = False) -> list[dict[str, object]]:
        config = CollectRun(out=out, tasks=("twist", "push"), trials=1, demonstrator="interpolation", quiet=True,
                            sweep=SweepOptions(workers=workers, resume_file=out / "sweep.jsonl", resume=resume))
        return [{**vars(r), "folder": Path(r.folder).name} for r in collect(config)]

    alone = run(tmp_path / "one", 1)
    assert run(tmp_path / "two", 2) == alone
    episodes = sorted(p.name for p in (tmp_path / "two").rglob("episode_*.h5"))
    assert episodes == sorted(p.name for p in (tmp_path / "one").rglob("episode_*.h5")) and episodes
    assert run(tmp_path / "two", 2, resume=True) == alone  # both tasks taken from the file
    assert sorted(p.name for p in (tmp_path / "two").rglob("episode_*.h5")) == episodes  # none recorded again
