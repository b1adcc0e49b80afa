"""The engines of `lola suite`: where the episodes run.

- ``local``: worker processes on this machine ("spawn" context, one episode at a time each;
  with one worker, the episodes run in this process, one after another);
- ``ray``: one Ray task per episode (``ray.init(address=ADDR)``, or a local Ray instance
  without an address).

Both call ``on_done(index, record)`` in this process as each episode finishes (the suite
writes its file at once) and pin one BLAS thread per worker (`WORKER_ENV`). A worker
process that dies (killed, out of memory, a crash in native code) is retried once, then
its episode is an error row and the suite goes on: the local pool starts a new process,
Ray resubmits the task (``max_retries=1``). Ctrl-C (KeyboardInterrupt in this process)
stops the workers, cancels what is left and propagates.
"""

from __future__ import annotations

import contextlib
import os
import signal
from collections.abc import Callable, Iterator, Sequence
from multiprocessing import get_context
from multiprocessing.connection import wait

from scripts.exceptions import UsageError
from scripts.suite_episode import WORKER_ENV, EpisodeJob, job_record, run_job

ENGINES = ("local", "ray")
#: Attempts of an episode whose worker died: the first and one retry.
ATTEMPTS = 2
#: Seconds to wait for a worker process to end after it was asked to.
JOIN_TIMEOUT_S = 5.0
#: Ray: results collected per `ray.wait` call, and its longest wait [s] for fewer.
WAIT_BATCH = 64
WAIT_S = 0.5

OnDone = Callable[[int, dict], None]
#: ``on_start(index, job, attempt, pid)``: a local worker process `pid` took the episode.
OnStart = Callable[[int, EpisodeJob, int, int], None]


@contextlib.contextmanager
def _environment(values: dict[str, str]) -> Iterator[None]:
    """`values` set in os.environ (what a spawned process inherits), restored on exit."""
    before = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in before.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _worker_main(conn, runner) -> None:
    """A local worker: run the jobs it receives until it receives None."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's to handle
    os.environ.setdefault("MUJOCO_GL", "egl")
    while True:
        job = conn.recv()
        if job is None:
            return
        conn.send(runner(job))


class _Worker:
    def __init__(self, ctx, runner) -> None:
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_main, args=(child, runner), daemon=True)
        with _environment(WORKER_ENV):
            self.process.start()
        child.close()
        self.index: int | None = None  # the episode it runs

    def stop(self, force: bool) -> None:
        if force:
            self.process.kill()
        else:
            with contextlib.suppress(OSError):
                self.conn.send(None)
        self.process.join(JOIN_TIMEOUT_S)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(JOIN_TIMEOUT_S)
        self.conn.close()


def run_local(
    jobs: Sequence[EpisodeJob],
    workers: int,
    on_done: OnDone,
    on_start: OnStart | None = None,
    runner: Callable[[EpisodeJob], dict] = run_job,
) -> None:
    """Run `jobs` in `workers` processes (in this process when 1), in job order."""
    if workers == 1:
        for i, job in enumerate(jobs):
            if on_start is not None:
                on_start(i, job, 1, os.getpid())
            on_done(i, runner(job))  # Ctrl-C: run_episode raises EpisodeInterrupted
        return
    ctx = get_context("spawn")
    queue = list(range(len(jobs)))[::-1]  # popped from the end: job order
    attempts = [0] * len(jobs)
    pool: list[_Worker] = []

    def assign(worker: _Worker) -> None:
        i = queue.pop()
        attempts[i] += 1
        worker.index = i
        with contextlib.suppress(OSError):  # a process that died: its sentinel tells
            worker.conn.send(jobs[i])
        if on_start is not None:
            on_start(i, jobs[i], attempts[i], worker.process.pid)

    try:
        pool = [_Worker(ctx, runner) for _ in range(min(workers, len(jobs)))]
        for w in pool:
            assign(w)
        while any(w.index is not None for w in pool):
            busy = {w.conn: w for w in pool if w.index is not None}
            sentinels = {w.process.sentinel: w for w in busy.values()}
            for ready in wait([*busy, *sentinels]):
                w = busy.get(ready) or sentinels[ready]
                if w.index is None:
                    continue  # both its pipe and its sentinel were ready
                i = w.index
                try:
                    record = w.conn.recv() if ready is w.conn or w.conn.poll() else None
                except (EOFError, OSError):
                    record = None
                w.index = None
                if record is None:  # the process died with the episode
                    w.process.join(JOIN_TIMEOUT_S)
                    code = w.process.exitcode
                    w.conn.close()
                    pool.remove(w)
                    if attempts[i] < ATTEMPTS:
                        queue.append(i)  # retried next
                    else:
                        on_done(i, job_record(jobs[i], error=_died(code, attempts[i])))
                    if queue:
                        w = _Worker(ctx, runner)  # a new process in its place
                        pool.append(w)
                else:
                    on_done(i, record)
                if queue and w in pool:
                    assign(w)
        for w in pool:
            w.stop(force=False)
    except BaseException:
        for w in pool:
            w.stop(force=True)
        raise


def _died(exitcode: int | None, attempts: int) -> str:
    how = f"exit code {exitcode}"
    if exitcode is not None and exitcode < 0:
        try:
            how = f"killed by signal {signal.Signals(-exitcode).name}"
        except ValueError:
            how = f"killed by signal {-exitcode}"
    return f"WorkerDied: the worker process died ({how}) in each of {attempts} attempts"


# --------------------------------------------------------------------------------------
# Ray


def import_ray():
    """The `ray` module, or a UsageError that names the extra to install."""
    try:
        import ray
    except ImportError as err:
        raise UsageError(
            "--engine ray needs Ray, which is not installed: pip install -e '.[cluster]' "
            "(or use --engine local, the default)"
        ) from err
    return ray


def ray_task_name(job: EpisodeJob) -> str:
    """The Ray task's name (its worker's process title is ``ray::<name>``)."""
    return f"lola:{job.name}"


@contextlib.contextmanager
def ray_session(address: str | None, workers: int | None) -> Iterator[object]:
    """Ray connected: to `address`, else to the instance this process started already (the
    tests'), else as ``ray.init()`` does (RAY_ADDRESS, the instance of ``ray start`` on this
    machine, or a new local instance of `workers` CPUs, all without). Shut down on exit
    only when started here."""
    ray = import_ray()
    started = False
    if not ray.is_initialized():
        kwargs = {"include_dashboard": False, "log_to_driver": False}
        try:
            if address:
                ray.init(address=address, **kwargs)
            else:
                ray.init(num_cpus=workers, **kwargs)
        except ValueError as err:  # e.g. num_cpus given to the instance of `ray start`
            raise UsageError(
                f"Ray: {' '.join(str(err).split())}; without --address Ray joins RAY_ADDRESS "
                "or the instance 'ray start' left on this machine: drop --workers, or stop it "
                "('ray stop')"
            ) from err
        except ConnectionError as err:
            raise UsageError(
                f"--address {address}: cannot connect to a Ray cluster there ({err}); start "
                "one with 'ray start --head' and give its address, or leave --address out "
                "for a local Ray instance"
            ) from err
        started = True
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()


def run_ray(
    jobs: Sequence[EpisodeJob],
    on_done: OnDone,
    address: str | None = None,
    workers: int | None = None,
    info: dict | None = None,
) -> None:
    """Run each job as a Ray task (one CPU each, retried once if its worker dies). `info`,
    if given, receives ``cpus``: the CPUs of the Ray instance or cluster joined (the most
    episodes that run at once)."""
    with ray_session(address, workers) as ray:
        if info is not None:
            info["cpus"] = int(ray.cluster_resources().get("CPU", 0))
        task = ray.remote(num_cpus=1, max_retries=ATTEMPTS - 1, retry_exceptions=False)(run_job)
        env = {"env_vars": {**WORKER_ENV, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}}
        pending = {
            task.options(name=ray_task_name(job), runtime_env=env).remote(job): i
            for i, job in enumerate(jobs)
        }
        try:
            while pending:
                # up to WAIT_BATCH results per call: one call per result would scan all
                # pending references each time (quadratic in the suite's size)
                done, _ = ray.wait(
                    list(pending), num_returns=min(WAIT_BATCH, len(pending)), timeout=WAIT_S
                )
                for ref in done:
                    i = pending.pop(ref)
                    try:
                        record = ray.get(ref)
                    except ray.exceptions.RayError as err:  # the worker died twice, ...
                        record = job_record(jobs[i], error=_ray_error(err))
                    on_done(i, record)
        except BaseException:
            for ref in pending:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            raise


def _ray_error(err: BaseException) -> str:
    lines = [ln.strip() for ln in str(err).strip().splitlines() if ln.strip()]
    return f"{type(err).__name__}: {lines[0]}" if lines else type(err).__name__
