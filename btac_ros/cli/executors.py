"""Where the runs of ``btac robot`` and ``btac sweep`` execute: local processes or Ray.

Both executors take a picklable top-level function ``fn`` and a list of tasks and yield
``(task, fn(task))`` as the runs finish, in completion order. The caller never depends on
that order: every task carries its own seed, so a result is the same whichever executor,
worker or position in the queue ran it.

* ``local`` (the default): ``jobs`` fresh ('spawn') worker processes on this machine, each
  with single-threaded BLAS (:data:`WORKER_ENV`); ``jobs = 1`` runs in this process.
* ``ray``: one Ray task per run (``num_cpus=1``). Without ``address`` a Ray instance of
  ``jobs`` CPUs starts on this machine (and stops at the end); with ``address`` the runs go
  to that existing cluster, which receives this package as a ``py_modules`` runtime
  environment. Ray is the optional extra ``pip install .[cluster]``. If Ray is already
  initialised in this process (``ray.init(...)`` by the caller), that instance is used.
"""
from concurrent.futures import as_completed, ProcessPoolExecutor
import contextlib
import multiprocessing
import os
import pathlib

EXECUTORS = ('local', 'ray')
# Worker processes run one single-threaded simulation each: BLAS thread pools on 2-vectors
# only spin and steal the other core. (threadpoolctl is not a dependency, so the limits are
# set through the environment the spawned workers start with.)
WORKER_ENV = {'OMP_NUM_THREADS': '1', 'OPENBLAS_NUM_THREADS': '1', 'MKL_NUM_THREADS': '1'}


class ExecutorError(RuntimeError):
    """The executor cannot run (Ray missing, cluster unreachable); one line for the user."""


@contextlib.contextmanager
def _environ(values):
    """Set the environment variables ``values`` inside the block, then restore them."""
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def run(fn, tasks, executor='local', jobs=1, address=None):
    """Yield ``(task, fn(task))`` for every task as it finishes (see the module docstring)."""
    tasks = list(tasks)
    if executor not in EXECUTORS:
        raise ValueError(f'executor must be one of {", ".join(EXECUTORS)}, got {executor!r}')
    if not tasks:
        return
    if executor == 'ray':
        yield from _run_ray(fn, tasks, jobs, address)
    elif jobs <= 1:
        for task in tasks:
            yield task, fn(task)
    else:
        yield from _run_local(fn, tasks, jobs)


def _run_local(fn, tasks, jobs):
    context = multiprocessing.get_context('spawn')
    with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=context) as pool:
        with _environ(WORKER_ENV):  # the workers start (and read it) while tasks are submitted
            futures = {pool.submit(fn, task): task for task in tasks}
        try:
            for future in as_completed(futures):
                yield futures[future], future.result()
        finally:
            for future in futures:
                future.cancel()


def import_ray():
    """Return the ``ray`` module, or raise ExecutorError saying how to install it."""
    try:
        import ray
    except ImportError:
        raise ExecutorError("--executor ray needs Ray: pip install '.[cluster]'") from None
    return ray


def _run_ray(fn, tasks, jobs, address):
    ray = import_ray()
    started = not ray.is_initialized()
    if started:
        options = {'include_dashboard': False, 'log_to_driver': False,
                   'configure_logging': False}
        if address:
            import btac_ros
            package = pathlib.Path(btac_ros.__file__).resolve().parent
            options['runtime_env'] = {'py_modules': [str(package)]}
        else:
            options['num_cpus'] = max(1, jobs)
        try:
            ray.init(address=address or None, **options)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise ExecutorError(f'--address {address}: cannot start or reach Ray '
                                f'({str(exc).splitlines()[0] if str(exc) else exc})') from None
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(fn)
        pending = {remote.remote(task): task for task in tasks}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                yield pending.pop(ref), ray.get(ref)
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
