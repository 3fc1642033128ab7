"""Sweeps: many independent trials run as Ray tasks, in order, resumable.

``handsdk eval``, ``collect`` and ``rollouts`` hand their trials to :func:`run_sweep`. With one
worker and no cluster the trials run in this process, one after another; with ``workers`` > 1
they run as Ray tasks (https://docs.ray.io) on a local pool of that many processes, or on the
cluster at ``address`` (``ray://host:10001`` or ``auto``). Results come back in the trials'
order whatever order they finish in, and every trial draws its randomness from its own seed
(the trial carries it), never from the process that runs it, so 1, 2 or N workers give the
same results. One progress bar counts the trials of all workers.

With a ``resume_file`` every finished trial is appended to it at once (one JSON line: its key
and result), and a sweep started again with the same file takes the finished trials from it
instead of running them: a stopped sweep goes on where it stopped. A line cut short by the stop
is ignored (that trial runs again).

>>> import tempfile, pathlib
>>> log = pathlib.Path(tempfile.mkdtemp()) / "trials.jsonl"
>>> codec = SweepCodec(key=str, encode=lambda r: {"square": r}, decode=lambda d: d["square"])
>>> run_sweep([1, 2, 3], lambda n: n * n, codec, SweepOptions(resume_file=log), quiet=True)
[1, 4, 9]
>>> run_sweep([1, 2, 3, 4], lambda n: -1, codec, SweepOptions(resume_file=log), quiet=True)  # only 4 runs
[1, 4, 9, -1]
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Generic, TypeVar

from pydantic import BaseModel, ConfigDict, Field

from handsdk.extras import missing_extra
from handsdk.interfaces.errors import ConfigurationError, HandsdkError
from handsdk.progress import progress

__all__ = ["RESUME_FILE", "SweepCodec", "SweepError", "SweepOptions", "run_sweep"]

RESUME_FILE = "sweep.jsonl"  # the commands keep their finished trials in OUT/sweep.jsonl

logger = logging.getLogger(__name__)

Job = TypeVar("Job")
Result = TypeVar("Result")


class SweepError(HandsdkError, RuntimeError):
    """A trial failed on a Ray worker (the message names the trial and the worker's error)."""


class SweepOptions(BaseModel):
    """Where a sweep's trials run, and where finished ones are kept."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    workers: int = Field(1, ge=1, description="processes on a local Ray pool (1 and no address: this process)")
    address: str | None = Field(None, description="a running Ray cluster's address (ray://host:10001, auto)")
    resume_file: Path | None = Field(None, description="JSON lines of finished trials, written trial by trial")
    resume: bool = Field(True, description="take the finished trials in resume_file (False: start it afresh)")

    @property
    def uses_ray(self) -> bool:
        return self.workers > 1 or self.address is not None


@dataclass(frozen=True)
class SweepCodec(Generic[Job, Result]):
    """How a sweep names its trials and writes their results to the resume file.

    Attributes:
        key: a trial's name, unique in the sweep and the same in every run of it.
        encode: a result as JSON-able values.
        decode: the result back from them.
    """

    key: Callable[[Job], str]
    encode: Callable[[Result], Any]
    decode: Callable[[Any], Result]


def run_sweep(
    jobs: Sequence[Job],
    work: Callable[[Job], Result],
    codec: SweepCodec[Job, Result],
    options: SweepOptions | None = None,
    *,
    desc: str = "sweep",
    unit: str = "trials",
    quiet: bool = False,
    on_result: Callable[[Result], None] | None = None,
) -> list[Result]:
    """``work(job)`` for every job, in the jobs' order; finished ones from the resume file.

    ``work`` and the jobs travel to Ray workers by pickle (cloudpickle), so they must not hold
    open files or devices: each job builds what it runs on (a fresh rig from its seed).
    ``on_result`` sees each result as it arrives, the resumed ones first.

    Raises:
        ConfigurationError: two jobs with one key, or Ray asked for but not installed.
        SweepError: a trial raised on a Ray worker (a handsdk error raised in this process is
            passed on as it is).
    """
    options = options or SweepOptions()
    keys = [codec.key(job) for job in jobs]
    if len(set(keys)) != len(keys):
        raise ConfigurationError(f"{desc}: two trials share a key; each needs its own to be resumed")
    if options.resume_file is not None and not options.resume:
        options.resume_file.unlink(missing_ok=True)
    done = _read_finished(options.resume_file, codec, set(keys))
    results: dict[int, Result] = {}
    for i, key in enumerate(keys):
        if key in done:
            results[i] = done[key]
            if on_result is not None:
                on_result(done[key])
    todo = [i for i in range(len(jobs)) if i not in results]
    if results:
        logger.info("%s: %d of %d trials taken from %s", desc, len(results), len(jobs), options.resume_file)
    bar = progress(len(todo), desc, unit, quiet=quiet)
    finished: Generator[tuple[int, Result], None, None] = (
        _run_on_ray(jobs, keys, todo, work, options) if options.uses_ray else ((i, work(jobs[i])) for i in todo))
    try:
        for i, result in finished:
            results[i] = result
            _append(options.resume_file, keys[i], codec.encode(result))
            if on_result is not None:
                on_result(result)
            bar.update()
    finally:
        finished.close()  # a stopped sweep stops its pool now, not when the generator is collected
        bar.close()
    return [results[i] for i in range(len(jobs))]


def _read_finished(path: Path | None, codec: SweepCodec[Job, Result], wanted: set[str]) -> dict[str, Result]:
    """The results in a resume file whose keys this sweep has (a cut line is skipped)."""
    if path is None or not path.is_file():
        return {}
    text = path.read_text()
    if text and not text.endswith("\n"):  # the stop cut the last line: new ones start on their own
        with path.open("a") as f:
            f.write("\n")
    done: dict[str, Result] = {}
    for number, line in enumerate(text.splitlines(), 1):
        try:
            record = json.loads(line)
            key = record["key"]
            if key in wanted:
                done[key] = codec.decode(record["result"])
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
            logger.warning("%s:%d: not a finished trial (%s), it runs again", path, number, err)
    return done


def _append(path: Path | None, key: str, encoded: Any) -> None:
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a") as f:  # one line per trial, written as soon as it finished
        f.write(json.dumps({"key": key, "result": encoded}) + "\n")
        f.flush()


def _call(work: Callable[[Job], Result], job: Job) -> Result:
    """What a Ray worker runs: one trial (module level, so Ray pickles it by reference)."""
    return work(job)


def _run_on_ray(jobs: Sequence[Job], keys: Sequence[str], todo: list[int], work: Callable[[Job], Result],
                options: SweepOptions) -> Generator[tuple[int, Result], None, None]:
    """Each job of ``todo`` as a Ray task; yields (index, result) as they finish."""
    try:
        import ray
    except ImportError as err:
        raise missing_extra("ray", "sweeps on several workers (--workers, --ray-address)") from err
    started = not ray.is_initialized()
    if started:
        if options.address is None:
            ray.init(num_cpus=options.workers, include_dashboard=False, logging_level=logging.WARNING,
                     log_to_driver=False)
        else:
            ray.init(address=options.address, logging_level=logging.WARNING)
    try:
        remote: Any = ray.remote(num_cpus=1, max_retries=0)(_call)
        shared_work = ray.put(work)  # sent once, not with every trial
        pending = {remote.remote(shared_work, jobs[i]): i for i in todo}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            i = pending.pop(ready[0])
            try:
                result = ray.get(ready[0])
            except ray.exceptions.RayTaskError as err:
                cause = err.cause
                if isinstance(cause, HandsdkError):
                    raise cause from err
                raise SweepError(f"trial {keys[i]} failed on a Ray worker: {cause!r}") from err
            yield i, result
    finally:
        if started:
            ray.shutdown()
