"""Running a sweep: every scenario of a configuration, in parallel, each written as it finishes.

Scenarios run in worker processes on this machine (:func:`sweep`'s ``workers``: both cores
by default; one runs in this process) or on a ``dask.distributed`` cluster (``client`` or
``scheduler``). Either way the results come back here and only this process writes the store
(:mod:`~turbine_sym.sweeps.store`), so the store needs no coordination between machines. A
worker builds the turbine's model once and loads the compiled fast path from the disk cache
(compiling it once per machine); K* is computed once per operating point.

Rerunning a sweep into the same folder runs only what is not done yet. At most
``IN_FLIGHT_PER_WORKER`` scenarios per worker are submitted and not yet finished at any
time, so a sweep of a million scenarios holds a few dozen futures, not a million.
"""

from __future__ import annotations

import itertools
import logging
import multiprocessing
import os
import time
from collections import Counter
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..control.settings import ESCSettings
from ..errors import ParameterError, TurbineSymError
from ..plant.model import TurbineModel, build_model
from ..plant.optimum import find_optimum
from ..plant.turbine import Turbine
from ..simulation import simulate as simulate_module
from ..simulation.result import ESCResult
from ..simulation.simulate import simulate_esc
from .config import SweepConfig, read_sweep_config
from .store import SweepStore
from .variables import FAILED_STATUSES

__all__ = ["SweepSummary", "run_scenario", "sweep"]

#: Merge the journal into the Zarr arrays at least this often while sweeping (s).
MERGE_SECONDS = 10.0

#: ... or when this many scenarios wait in the journal.
MERGE_ENTRIES = 1000

#: Scenarios submitted and not yet finished, per worker: enough to keep every worker busy.
IN_FLIGHT_PER_WORKER = 4


@dataclass(frozen=True)
class SweepSummary:
    """What one call of :func:`sweep` did.

    Parameters
    ----------
    folder : Path
        The store.
    total : int
        Scenarios in the configuration.
    done_before : int
        Scenarios already finished when the call started (skipped).
    ran : int
        Scenarios run by this call.
    statuses : dict
        Count of each status among the scenarios run by this call.
    seconds : float
        Wall time of the call (s).
    workers : str
        Where the scenarios ran (``"this process"``, ``"2 processes"``, a scheduler).
    failed : int
        Scenarios of the whole sweep (finished before or by this call) that have no result:
        status ``integrator_failed`` or ``error``
        (:data:`~turbine_sym.sweeps.variables.FAILED_STATUSES`).
    run_seconds : list of float
        Each scenario's own wall time on its worker (s), in completion order.
    """

    folder: Path
    total: int
    done_before: int
    ran: int
    statuses: dict[str, int]
    seconds: float
    workers: str
    failed: int
    run_seconds: list[float] = field(default_factory=list, repr=False)

    def as_dict(self) -> dict[str, object]:
        """The summary in JSON-ready form, without the per-run times.

        Returns
        -------
        dict
            ``folder``, ``total``, ``done_before``, ``ran``, ``statuses``, ``seconds`` (s),
            ``workers`` and ``failed``.
        """
        return {
            "folder": str(self.folder),
            "total": self.total,
            "done_before": self.done_before,
            "ran": self.ran,
            "statuses": dict(self.statuses),
            "seconds": self.seconds,
            "workers": self.workers,
            "failed": self.failed,
        }


# -- the worker side --------------------------------------------------------------------------
_MODELS: dict[str, TurbineModel] = {}
_OPTIMA: dict[tuple[str, float, float | None], float] = {}
_TURBINE: list[Turbine] = []


def _model(turbine: Turbine) -> TurbineModel:
    key = turbine.fingerprint()
    if key not in _MODELS:
        _MODELS[key] = build_model(turbine)
    return _MODELS[key]


def _K_star(model: TurbineModel, settings: ESCSettings) -> float:
    key = (model.turbine.fingerprint(), settings.V, settings.pitch_deg)
    if key not in _OPTIMA:
        _OPTIMA[key] = find_optimum(model, settings.operating_point).K_star
    return _OPTIMA[key]


def _interval_means(t: np.ndarray, y: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Mean of ``y`` over each interval of ``grid`` ending at its points (the value at the
    first point), trapezoids on the samples; NaN past the samples."""
    integral = np.concatenate([[0.0], np.cumsum(np.diff(t) * (y[1:] + y[:-1]) / 2)])
    at = np.interp(grid, t, integral)
    means = np.empty(grid.size)
    means[0] = y[0]
    means[1:] = np.diff(at) / np.diff(grid)
    means[grid > t[-1]] = np.nan
    return means


def _reduce(index: int, result: ESCResult, grid: np.ndarray, seconds: float) -> dict:
    settling = result.settling()
    K_tilde = np.interp(grid, result.t, result.K_tilde)
    K_tilde[grid > result.t_stop] = np.nan
    drift = settling["drift_over_Kstar"]
    return {
        "index": index,
        "K_final_over_Kstar": result.K_final_over_Kstar,
        "status": result.status,
        "settled": bool(settling["settled"]),
        "t_stop": result.t_stop,
        "drift_over_Kstar": np.nan if drift is None else drift,
        "K_star": result.K_star,
        "scheme": str(result.integrator.get("scheme", "")),
        "step": float(result.integrator.get("step", np.nan)),
        "run_seconds": seconds,
        "message": result.message[:200],
        "K_tilde": K_tilde,
        "P_r": _interval_means(result.t, result.P_r, grid),
        "P_g": _interval_means(result.t, result.P_g, grid),
    }


def _failed(index: int, grid: np.ndarray, seconds: float, err: Exception) -> dict:
    return {
        "index": index,
        "K_final_over_Kstar": np.nan,
        "status": "error",
        "settled": False,
        "t_stop": np.nan,
        "drift_over_Kstar": np.nan,
        "K_star": np.nan,
        "scheme": "",
        "step": np.nan,
        "run_seconds": seconds,
        "message": str(err)[:200],
        **{name: np.full(grid.size, np.nan) for name in ("K_tilde", "P_r", "P_g")},
    }


def run_scenario(config: SweepConfig, turbine: Turbine, index: int, grid: np.ndarray) -> dict:
    """Run one scenario of a sweep and reduce it to its record for the store.

    A scenario whose settings the turbine cannot run (no steady state, for instance) has
    status ``error`` and the reason as its message; it raises nothing of the package's own.

    Parameters
    ----------
    config : SweepConfig
        The sweep.
    turbine : Turbine
        Its turbine, loaded (the model is built once per worker process).
    index : int
        The scenario (C order over the grid).
    grid : numpy.ndarray
        Times of the stored trajectories (s).

    Returns
    -------
    dict
        ``index``, the scalars of the store (``K_final_over_Kstar``, ``status``,
        ``settled``, ``t_stop`` [s], ``drift_over_Kstar``, ``K_star`` [N m s^2],
        ``scheme``, ``step`` [s], ``run_seconds`` [s], ``message``) and the trajectories on
        ``grid``: ``K_tilde`` (N m s^2, interpolated) and ``P_r``, ``P_g`` (W, the means over
        each interval ending at a grid point); NaN past the run's stop.
    """
    start = time.perf_counter()
    model = _model(turbine)
    settings = config.settings_at(index)
    try:
        with _quiet_runs():
            result = simulate_esc(model, settings, K_star=_K_star(model, settings))
    except TurbineSymError as err:
        return _failed(index, grid, time.perf_counter() - start, err)
    return _reduce(index, result, grid, time.perf_counter() - start)


@contextmanager
def _quiet_runs() -> Iterator[None]:
    """Without the per-run log line of a stopped run: a sweep keeps it as the status and
    message of the scenario (thousands of them would flood the log)."""
    log = logging.getLogger(simulate_module.__name__)
    level = log.level
    log.setLevel(max(level, logging.WARNING))
    try:
        yield
    finally:
        log.setLevel(level)


def _initialize(turbine: Turbine) -> None:
    _TURBINE[:] = [turbine]
    _model(turbine)


def _run_in_process(config: SweepConfig, index: int, grid: np.ndarray) -> dict:
    return run_scenario(config, _TURBINE[0], index, grid)


# -- the writer side --------------------------------------------------------------------------
def _as_config(config: SweepConfig | str | Path | Mapping[str, Any]) -> SweepConfig:
    if isinstance(config, SweepConfig):
        return config
    if isinstance(config, Mapping):
        return SweepConfig.from_mapping(config)
    return read_sweep_config(config)


def _cores() -> int:
    """Cores this process may use (its CPU affinity where the platform says)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def _start_method() -> str:
    """``fork`` where the platform has it (the workers inherit the model, K* and the
    compiled code the first run built here, and start at once), else ``spawn``."""
    return "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"


def _bounded(
    submit: Callable[[int], Any], wait: Callable[..., Any], pending: np.ndarray, limit: int
) -> Iterator[dict]:
    """The results of ``submit(index)`` for every pending index as they finish, with at most
    ``limit`` submitted and not yet taken; those still running are cancelled when the
    consumer stops. ``wait`` is ``concurrent.futures.wait`` or ``distributed.wait``."""
    indices = (int(i) for i in pending)
    running = {submit(i) for i in itertools.islice(indices, limit)}
    try:
        while running:
            finished, unfinished = wait(running, return_when=FIRST_COMPLETED)
            running = set(unfinished)
            for future in finished:
                yield future.result()
                running.update(submit(i) for i in itertools.islice(indices, 1))
    finally:
        for future in running:
            future.cancel()


def _pooled(pool: ProcessPoolExecutor, config, pending, grid, limit: int) -> Iterator[dict]:
    """The scenarios run in the pool, at most ``limit`` in flight, as they finish."""
    return _bounded(
        lambda i: pool.submit(_run_in_process, config, i, grid), wait_futures, pending, limit
    )


def _distributed(config, turbine, pending, grid, client) -> Iterator[dict]:
    """The scenarios run on the cluster, :data:`IN_FLIGHT_PER_WORKER` per worker thread in
    flight, as they finish."""
    from distributed import wait

    config, turbine, grid = client.scatter([config, turbine, grid], broadcast=True)
    threads = max(1, sum(client.nthreads().values()))
    return _bounded(
        lambda i: client.submit(run_scenario, config, turbine, i, grid),
        wait,
        pending,
        IN_FLIGHT_PER_WORKER * threads,
    )


def sweep(
    config: SweepConfig | str | Path | Mapping[str, Any],
    out: str | Path,
    *,
    workers: int | None = None,
    client: Any = None,
    scheduler: str | None = None,
    progress: bool | None = None,
) -> SweepSummary:
    """Run every scenario of ``config`` not yet done in ``out``, writing each as it finishes.

    Parameters
    ----------
    config : SweepConfig or str or Path or mapping
        The sweep (a TOML file's path, or its mapping; see :mod:`~turbine_sym.sweeps.config`).
    out : str or Path
        The store folder; open it with :func:`~turbine_sym.sweeps.store.open_sweep`.
    workers : int, optional
        Worker processes on this machine (default: one per core; 1 runs in this process).
    client : dask.distributed.Client, optional
        Run on this cluster instead.
    scheduler : str, optional
        Address of a dask scheduler to connect to (instead of ``client``).
    progress : bool, optional
        Show a progress bar (tqdm, on stderr); default: when stderr is a terminal.

    Returns
    -------
    SweepSummary
        How many scenarios there are, were done before and ran now, their statuses and
        times, where they ran, and how many of the whole sweep have no result.

    Raises
    ------
    SettingsError
        For an invalid configuration (before anything runs).
    ParameterError
        If ``workers`` is not an integer in [1, 1024].
    SweepStoreError
        If ``out`` holds another sweep or files of no sweep, another sweep is writing
        there, or the store is damaged (a journal file or a chunk; see
        :mod:`~turbine_sym.sweeps.store`).
    """
    from tqdm import tqdm

    config = _as_config(config)
    if workers is not None and (not isinstance(workers, int) or not 1 <= workers <= 1024):
        raise ParameterError("workers", "an integer in [1, 1024]", workers)
    turbine = config.load_turbine()
    store = SweepStore(out)
    started = time.perf_counter()
    with store.locked(), ExitStack() as stack:
        record = store.prepare(config, turbine)
        grid = np.asarray(record["time"], dtype=float)
        store.merge()
        done = store.done()
        pending = np.setdiff1d(np.arange(config.size), done)
        if scheduler is not None and client is None:
            from distributed import Client

            client = stack.enter_context(Client(scheduler))
        statuses: Counter[str] = Counter()
        seconds: list[float] = []

        def keep(result: dict) -> None:
            store.record(result)
            statuses[result["status"]] += 1
            seconds.append(float(result["run_seconds"]))

        count = max(1, min(workers or _cores(), pending.size))
        if client is not None:
            where = f"dask scheduler {client.scheduler.address}"
            results = _distributed(config, turbine, pending, grid, client)
        elif count == 1:
            where = "this process"
            results = (run_scenario(config, turbine, int(i), grid) for i in pending)
        else:
            where = f"{count} processes"
            # The first run, here, builds what every run needs (model, K*, compiled code,
            # also into the disk cache); forked workers inherit it instead of each building it.
            keep(run_scenario(config, turbine, int(pending[0]), grid))
            pool = stack.enter_context(
                ProcessPoolExecutor(
                    count,
                    mp_context=multiprocessing.get_context(_start_method()),
                    initializer=_initialize,
                    initargs=(turbine,),
                )
            )
            results = _pooled(pool, config, pending[1:], grid, IN_FLIGHT_PER_WORKER * count)
        last_merge = time.perf_counter()
        bar = stack.enter_context(
            tqdm(
                total=config.size,
                initial=done.size + len(seconds),
                unit="run",
                desc=f"sweep {Path(out).name}",
                disable=None if progress is None else not progress,
            )
        )
        for result in results:
            keep(result)
            bar.update()
            waiting = len(seconds) % MERGE_ENTRIES == 0
            if waiting or time.perf_counter() - last_merge > MERGE_SECONDS:
                store.merge()
                last_merge = time.perf_counter()
        store.merge()
        failed = sum(n for status, n in store.statuses().items() if status in FAILED_STATUSES)
    return SweepSummary(
        folder=Path(out),
        total=config.size,
        done_before=int(done.size),
        ran=len(seconds),
        statuses=dict(statuses),
        seconds=time.perf_counter() - started,
        workers=where,
        failed=failed,
        run_seconds=seconds,
    )
