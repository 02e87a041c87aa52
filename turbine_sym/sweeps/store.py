"""A sweep's results on disk: labelled Zarr arrays, a journal of finished scenarios, and the
configuration they belong to.

Layout of the output folder ``DIR``::

    sweep.json      the configuration, its fingerprint, the turbine, the package version
    results.zarr/   Zarr (format 2) arrays, one dimension per swept field (+ ``time``)
    journal/        one file per finished scenario not yet merged into results.zarr
    .lock           held by the one sweep writing here

Durability. A scenario is written to ``journal/`` the moment it finishes (a temporary file
renamed into place, so a file there is always complete), and merged into ``results.zarr``
in batches: its values first, its ``done`` flag last, and only then is its journal file
removed. A process killed at any point therefore loses no finished scenario, and a scenario
whose values were written but not flagged done is read as pending and run again: a
half-written scenario is never read as done. :func:`open_sweep` reads both, the journal
over the merged arrays.

A folder holds one sweep: a run with another configuration (other grid, settings, turbine
content or trajectory spacing), other input files' bytes (a wind series file edited since),
another version of turbine_sym or other code (:func:`~turbine_sym.code_digest.code_digest`) is
refused, never mixed in.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

import numpy as np
import xarray as xr
import zarr

from .. import __version__
from ..code_digest import code_digest
from ..errors import SweepStoreError
from ..io import atomic_write, atomic_write_json
from ..plant.turbine import Turbine
from .config import SweepConfig
from .variables import SCALARS, TRAJECTORIES

__all__ = ["FORMAT", "SweepStore", "open_sweep"]

#: Format tag of ``sweep.json`` and of the Zarr group's attributes.
FORMAT = "turbine_sym.sweep/2"

#: Largest number of scenarios in one chunk of a per-scenario variable.
_SCALAR_CHUNK = 65_536

#: Largest chunk of a trajectory variable (bytes).
_TRAJECTORY_CHUNK_BYTES = 4_000_000


def _chunks(shape: tuple[int, ...], limit: int) -> tuple[int, ...]:
    """Chunk shape of at most ``limit`` scenarios, whole trailing dimensions first (the
    scenarios run in C order, so a batch of finished scenarios touches few chunks)."""
    chunks = [1] * len(shape)
    room = max(1, limit)
    for axis in reversed(range(len(shape))):
        chunks[axis] = min(shape[axis], room)
        room //= shape[axis]
        if room < 1:
            break
    return tuple(chunks)


class SweepStore:
    """The output folder of one sweep (see the module docstring).

    Parameters
    ----------
    folder : str or Path
        The folder.
    """

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.record_path = self.folder / "sweep.json"
        self.zarr_path = self.folder / "results.zarr"
        self.journal = self.folder / "journal"

    # -- creation and checks -------------------------------------------------------------
    def prepare(self, config: SweepConfig, turbine: Turbine) -> dict:
        """Create the store for a sweep, or check that it holds this very sweep.

        Parameters
        ----------
        config : SweepConfig
            The sweep.
        turbine : Turbine
            Its turbine, loaded (its content enters the fingerprint).

        Returns
        -------
        dict
            The record of ``sweep.json``.

        Raises
        ------
        SweepStoreError
            If the folder holds a sweep of another configuration (saying what differs).
        """
        record = _record(config, turbine)
        if self.record_path.exists():
            theirs = self.read_record()
            if theirs.get("fingerprint") != record["fingerprint"]:
                raise SweepStoreError(
                    f"{self.folder}: holds a sweep of another configuration "
                    f"({_difference(theirs, record)}); use another --out folder"
                )
            if not self.zarr_path.exists():
                self._create_arrays(record)
            return theirs
        self.folder.mkdir(parents=True, exist_ok=True)
        self._create_arrays(record)
        atomic_write_json(self.record_path, record)
        return record

    def read_record(self) -> dict:
        """The contents of ``sweep.json``.

        Returns
        -------
        dict
            The format, the configuration's fingerprint, the configuration, its source, the
            turbine's name and fingerprint, the package version, the dimensions, shape and
            coordinates, and the trajectories' ``time`` grid (s).

        Raises
        ------
        SweepStoreError
            If it is missing, unreadable or of another format.
        """
        try:
            record = json.loads(self.record_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as err:
            raise SweepStoreError(f"{self.folder}: not a sweep store ({err})") from None
        if not isinstance(record, dict) or record.get("format") != FORMAT:
            raise SweepStoreError(f"{self.folder}: not a {FORMAT!r} sweep store")
        return record

    def _create_arrays(self, record: dict) -> None:
        """Write the empty arrays to a temporary folder, then rename it into place."""
        dims, shape = record["dims"], tuple(record["shape"])
        time = np.asarray(record["time"], dtype=float)
        building = self.folder / f".results.zarr.{os.getpid()}.tmp"
        shutil.rmtree(building, ignore_errors=True)
        group = zarr.open_group(str(building), mode="w", zarr_format=2)
        for name, values in record["coordinates"].items():
            data = np.asarray(values)
            array = group.create_array(
                name,
                shape=data.shape,
                chunks=data.shape,
                dtype=data.dtype,
                attributes={"_ARRAY_DIMENSIONS": [name]},
            )
            array[...] = data
        array = group.create_array(
            "time",
            shape=time.shape,
            chunks=time.shape,
            dtype="f8",
            attributes={"_ARRAY_DIMENSIONS": ["time"], "units": "s"},
        )
        array[...] = time
        scalar_chunks = _chunks(shape, _SCALAR_CHUNK)
        for name, (dtype, fill, unit, text) in {
            **SCALARS,
            "done": ("?", False, "", "finished and merged (open_sweep adds the journal)"),
        }.items():
            group.create_array(
                name,
                shape=shape,
                chunks=scalar_chunks,
                dtype=dtype,
                fill_value=fill,
                attributes={"_ARRAY_DIMENSIONS": dims, "units": unit, "long_name": text},
            )
        per = max(1, _TRAJECTORY_CHUNK_BYTES // (8 * time.size))
        for name, (unit, text) in TRAJECTORIES.items():
            group.create_array(
                name,
                shape=(*shape, time.size),
                chunks=(*_chunks(shape, per), time.size),
                dtype="f8",
                fill_value=np.nan,
                attributes={"_ARRAY_DIMENSIONS": [*dims, "time"], "units": unit, "long_name": text},
            )
        group.attrs.update({"format": FORMAT, "sweep": json.dumps(record)})
        shutil.rmtree(self.zarr_path, ignore_errors=True)
        os.replace(building, self.zarr_path)

    @contextmanager
    def locked(self) -> Iterator[None]:
        """Hold the folder's lock while writing.

        Yields
        ------
        None
            Control to the block, with the lock (``.lock``, an exclusive ``flock``) held.

        Raises
        ------
        SweepStoreError
            If another sweep is writing into the folder.
        """
        self.folder.mkdir(parents=True, exist_ok=True)
        with (self.folder / ".lock").open("a") as handle:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise SweepStoreError(
                    f"{self.folder}: another sweep is writing here; wait for it or use "
                    "another --out folder"
                ) from None
            try:
                yield
            finally:
                fcntl.flock(handle, fcntl.LOCK_UN)

    # -- scenarios -------------------------------------------------------------------------
    def record(self, scenario: dict) -> None:
        """Write one finished scenario to the journal (atomically, synced to disk).

        Parameters
        ----------
        scenario : dict
            Its record, as :func:`~turbine_sym.sweeps.runner.run_scenario` returns it
            (``index``, :data:`SCALARS` and :data:`TRAJECTORIES`).
        """
        arrays = {name: np.asarray(scenario[name]) for name in (*SCALARS, *TRAJECTORIES)}
        atomic_write(
            self.journal / f"{int(scenario['index'])}.npz",
            lambda stream: np.savez(stream, index=np.int64(scenario["index"]), **arrays),
        )

    def journal_entries(self) -> dict[int, dict]:
        """The complete journal files, by scenario index (temporary files are skipped).

        Returns
        -------
        dict
            Scenario index -> its record (``index``, :data:`SCALARS`, :data:`TRAJECTORIES`).
        """
        entries = {}
        if not self.journal.is_dir():
            return entries
        for path in self.journal.glob("[0-9]*.npz"):
            try:
                with np.load(path, allow_pickle=False) as data:
                    entries[int(data["index"])] = {k: data[k][()] for k in data.files}
            except FileNotFoundError:  # merged and removed meanwhile by the writing sweep
                continue
        return entries

    def done(self) -> np.ndarray:
        """The finished scenarios, merged or in the journal.

        Returns
        -------
        numpy.ndarray
            Their flat indices (C order over the grid), sorted.
        """
        group = zarr.open_group(str(self.zarr_path), mode="r", zarr_format=2)
        merged = np.flatnonzero(np.asarray(group["done"][...]).ravel())
        return np.union1d(merged, np.fromiter(self.journal_entries(), dtype=np.int64))

    def merge(self) -> int:
        """Merge the journal into the arrays: values, then the done flags, then remove the
        journal files.

        Returns
        -------
        int
            The number of scenarios merged.
        """
        entries = self.journal_entries()
        if not entries:
            return 0
        group = zarr.open_group(str(self.zarr_path), mode="r+", zarr_format=2)
        shape = group["done"].shape
        order = np.array(sorted(entries))
        position = np.unravel_index(order, shape)
        for name, (dtype, _, _, _) in SCALARS.items():
            group[name].vindex[position] = np.array([entries[i][name] for i in order], dtype=dtype)
        n_time = group["time"].shape[0]
        where = (*(p[:, None] for p in position), np.arange(n_time)[None, :])
        for name in TRAJECTORIES:
            group[name].vindex[where] = np.stack([entries[i][name] for i in order])
        group["done"].vindex[position] = True
        for index in order:
            with suppress(FileNotFoundError):
                (self.journal / f"{index}.npz").unlink()
        return order.size


def _record(config: SweepConfig, turbine: Turbine) -> dict:
    return {
        "format": FORMAT,
        "fingerprint": config.fingerprint(turbine),
        "config": config.as_dict(),
        "source": config.source,
        "turbine": turbine.name,
        "turbine_fingerprint": turbine.fingerprint(),
        "version": __version__,
        "code_digest": code_digest(),
        "inputs": config.input_digests(),
        "dims": list(config.dims),
        "shape": list(config.shape),
        "coordinates": {name: list(values) for name, values in config.grid},
        "time": config.time_grid().tolist(),
    }


def _difference(theirs: dict, mine: dict) -> str:
    """What differs between two sweep records, in a few words."""
    if theirs.get("turbine_fingerprint") != mine["turbine_fingerprint"]:
        return f"turbine {theirs.get('turbine')!r} with other content"
    a, b = theirs.get("config", {}), mine["config"]
    changed = [key for key in ("grid", "settings", "trajectory_step") if a.get(key) != b[key]]
    if changed:
        return "its " + " and ".join(changed) + " differ"
    inputs = theirs.get("inputs", {})
    edited = sorted(path for path, digest in mine["inputs"].items() if inputs.get(path) != digest)
    if edited:
        return "input file " + ", ".join(edited) + " changed since"
    if theirs.get("version") != mine["version"]:
        return f"turbine_sym {theirs.get('version')}, this is {mine['version']}"
    return "other code of turbine_sym " + mine["version"] + " (the code digest differs)"


def open_sweep(folder: str | Path) -> xr.Dataset:
    """The results of the sweep in ``folder``, finished or not, as an ``xarray.Dataset``.

    One dimension per swept field (named as the field) and ``time`` for the trajectories;
    variables :data:`SCALARS`, :data:`TRAJECTORIES` and ``done``. Scenarios not finished yet
    have ``status == "pending"`` and NaN values. The configuration is in ``attrs["sweep"]``
    (JSON). Read while a sweep writes, it shows what was finished when it was read (a batch
    merged in between may be missed: read again).

    Parameters
    ----------
    folder : str or Path
        The sweep's output folder.

    Returns
    -------
    xarray.Dataset
        The results, loaded into memory.

    Raises
    ------
    SweepStoreError
        If the folder is not a sweep store.
    """
    store = SweepStore(folder)
    record = store.read_record()
    try:
        ds = xr.open_zarr(
            str(store.zarr_path), consolidated=False, chunks=None, mask_and_scale=False
        ).load()
    except (OSError, ValueError, KeyError) as err:
        raise SweepStoreError(f"{store.folder}: results.zarr is unreadable ({err})") from None
    entries = store.journal_entries()
    shape = tuple(record["shape"])
    data = {name: ds[name].values.copy() for name in (*SCALARS, *TRAJECTORIES, "done")}
    for index, entry in entries.items():
        at = np.unravel_index(index, shape)
        for name in (*SCALARS, *TRAJECTORIES):
            data[name][at] = entry[name]
        data["done"][at] = True
    pending = ~data["done"]
    for name, (dtype, fill, _, _) in SCALARS.items():
        data[name] = np.asarray(data[name]).astype(dtype)
        data[name][pending] = fill
    for name in TRAJECTORIES:
        data[name][pending] = np.nan
    coordinates = {
        name: ds[name].values.astype(str) if ds[name].dtype == object else ds[name].values
        for name in (*record["dims"], "time")
    }
    return xr.Dataset(
        {name: (ds[name].dims, values, ds[name].attrs) for name, values in data.items()},
        coords={name: (name, values, ds[name].attrs) for name, values in coordinates.items()},
        attrs={"sweep": json.dumps(record), "turbine": record["turbine"]},
    )
