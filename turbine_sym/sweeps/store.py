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

Trust. A sweep writes only into a new or empty folder, or into one holding its own
``sweep.json``; any other folder (a ``results.zarr`` or ``journal/`` without a
``sweep.json``) is refused and nothing in it is merged or deleted. Each journal file carries
its sweep's fingerprint, and one of another sweep is refused, naming the file. Since a
journal file is renamed into place only once complete, a truncated or unreadable one was
damaged afterwards: it is refused, naming the file (remove it to run that scenario again),
never read as pending or done. Every chunk of the arrays is written even when it holds only
fill values, and ``done`` is written whole when the store is created, so a missing chunk that
holds a finished scenario, or a chunk that does not decode, is refused naming the variable,
never read as ``status ok`` with NaN values.

A folder holds one sweep: a run with another configuration (other grid, settings, turbine
content or trajectory spacing), other input files' bytes (a wind series file edited since),
another version of turbine_sym or other code (:func:`~turbine_sym.code_digest`) is
refused, never mixed in.
"""

from __future__ import annotations

import fcntl
import json
import math
import os
import shutil
import zipfile
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..code_digest import code_digest
from ..errors import SweepStoreError
from ..io import atomic_write, atomic_write_json
from ..plant.turbine import Turbine
from ..version import __version__
from .config import SweepConfig
from .variables import SCALARS, TRAJECTORIES

if TYPE_CHECKING:
    import xarray
    import zarr

__all__ = ["FORMAT", "SweepStore", "open_sweep"]

#: Format tag of ``sweep.json`` and of the Zarr group's attributes.
FORMAT = "turbine_sym.sweep/2"

#: What reading a damaged chunk or journal file raises (codecs raise RuntimeError or ValueError,
#: a truncated ``.npz`` zipfile.BadZipFile or EOFError).
_DAMAGE = (OSError, RuntimeError, ValueError, TypeError, KeyError, EOFError, zipfile.BadZipFile)

#: What a message about damaged arrays advises.
_DAMAGED = "the store is damaged: run the sweep into another --out folder"

#: The variable that says which scenarios are merged: scenario by scenario, written whole.
DONE = ("?", False, "", "finished and merged (open_sweep adds the journal)")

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
        self._record: dict | None = None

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
            If the folder holds a sweep of another configuration (saying what differs),
            files of no sweep (no ``sweep.json``), or arrays of another sweep.
        """
        record = _record(config, turbine)
        if self.record_path.exists():
            theirs = self.read_record()
            if theirs.get("fingerprint") != record["fingerprint"]:
                raise SweepStoreError(
                    f"{self.folder}: holds a sweep of another configuration "
                    f"({_difference(theirs, record)}); use another --out folder"
                )
        else:
            found = sorted(p.name for p in self.folder.glob("*") if p.name != ".lock")
            if found:
                raise SweepStoreError(
                    f"{self.folder}: expected a new or empty folder or a sweep store, found "
                    f"{', '.join(found[:5])} and no sweep.json; a sweep neither merges nor "
                    "deletes files it did not write: use another --out folder"
                )
            atomic_write_json(self.record_path, record)
            theirs = self._record = record
        if not self.zarr_path.exists():
            self._create_arrays(theirs)
        with self._opened("r") as group:
            if group.attrs.get("fingerprint") != theirs["fingerprint"]:
                raise SweepStoreError(
                    f"{self.zarr_path}: expected the arrays of the sweep of sweep.json "
                    f"(fingerprint {theirs['fingerprint'][:12]}...), found those of "
                    f"{str(group.attrs.get('fingerprint', 'no sweep'))[:12]}; use another "
                    "--out folder"
                )
        return theirs

    def read_record(self) -> dict:
        """The contents of ``sweep.json`` (read once per store object).

        Returns
        -------
        dict
            The format, the configuration's fingerprint, the configuration, its source, the
            turbine's name and fingerprint, the package version and code digest, the input
            files' digests, the dimensions, shape, coordinates and their units, and the
            trajectories' ``time`` grid (s).

        Raises
        ------
        SweepStoreError
            If it is missing, unreadable or of another format.
        """
        if self._record is not None:
            return self._record
        try:
            record = json.loads(self.record_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as err:
            raise SweepStoreError(f"{self.folder}: not a sweep store ({err})") from None
        if not isinstance(record, dict) or record.get("format") != FORMAT:
            raise SweepStoreError(f"{self.folder}: not a {FORMAT!r} sweep store")
        self._record = record
        return record

    @contextmanager
    def _opened(self, mode: str) -> Iterator[zarr.Group]:
        """The arrays, every chunk written even when it holds only fill values (a chunk is
        missing only when it was lost)."""
        import zarr

        with zarr.config.set({"array.write_empty_chunks": True}):
            try:
                group = zarr.open_group(str(self.zarr_path), mode=mode, zarr_format=2)
            except (OSError, ValueError, KeyError) as err:
                raise SweepStoreError(f"{self.zarr_path}: unreadable ({err})") from None
            yield group

    def _create_arrays(self, record: dict) -> None:
        """Write the arrays to a temporary folder, then rename it into place: coordinates
        without fill value, per-scenario variables and ``done`` written whole (pending)."""
        import zarr

        dims, shape = record["dims"], tuple(record["shape"])
        time = np.asarray(record["time"], dtype=float)
        building = self.folder / f".results.zarr.{os.getpid()}.tmp"
        shutil.rmtree(building, ignore_errors=True)
        with zarr.config.set({"array.write_empty_chunks": True}):
            group = zarr.open_group(str(building), mode="w", zarr_format=2)
            coordinates = {**record["coordinates"], "time": time}
            units = {**record["units"], "time": "s"}
            for name, values in coordinates.items():
                data = np.asarray(values)
                array = group.create_array(
                    name,
                    shape=data.shape,
                    chunks=data.shape,
                    dtype=str if data.dtype.kind == "U" else data.dtype,
                    fill_value=None,
                    attributes={"_ARRAY_DIMENSIONS": [name], "units": units[name]},
                )
                array[...] = data
            scalar_chunks = _chunks(shape, _SCALAR_CHUNK)
            for name, (dtype, pending, unit, text) in {**SCALARS, "done": DONE}.items():
                array = group.create_array(
                    name,
                    shape=shape,
                    chunks=scalar_chunks,
                    dtype=dtype,
                    fill_value=np.nan if dtype == "f8" else None,
                    attributes={"_ARRAY_DIMENSIONS": dims, "units": unit, "long_name": text},
                )
                array[...] = np.full(shape, pending).astype(dtype)
            per = max(1, _TRAJECTORY_CHUNK_BYTES // (8 * time.size))
            for name, (unit, text) in TRAJECTORIES.items():
                group.create_array(
                    name,
                    shape=(*shape, time.size),
                    chunks=(*_chunks(shape, per), time.size),
                    dtype="f8",
                    fill_value=np.nan,
                    attributes={
                        "_ARRAY_DIMENSIONS": [*dims, "time"],
                        "units": unit,
                        "long_name": text,
                    },
                )
            group.attrs.update(
                {
                    "format": FORMAT,
                    "fingerprint": record["fingerprint"],
                    "sweep": json.dumps(record),
                }
            )
        os.replace(building, self.zarr_path)

    def _done(self, group: zarr.Group) -> np.ndarray:
        """``done``, after checking that no chunk holding a merged scenario is missing."""
        with self._decoding("done"):
            array = group["done"]
            lost = array.nchunks - array.nchunks_initialized
        if lost:
            raise SweepStoreError(
                f"{self.zarr_path}: variable 'done' lost {lost} of its {array.nchunks} chunks; "
                f"{_DAMAGED}"
            )
        done = self._read(group, "done")
        position = np.argwhere(done)
        for name in (*SCALARS, *TRAJECTORIES):
            with self._decoding(name):
                array = group[name]
                chunks = np.unique(position // np.array(array.chunks[: done.ndim]), axis=0)
                extra = (0,) * (array.ndim - done.ndim)
                present = set(os.listdir(self.zarr_path / name))
                keys = (array.metadata.encode_chunk_key((*map(int, c), *extra)) for c in chunks)
                lost = sum(key not in present for key in keys)
            if lost:
                raise SweepStoreError(
                    f"{self.zarr_path}: variable {name!r} lost {lost} chunk(s) holding finished "
                    f"scenarios; {_DAMAGED}"
                )
        return done

    def _read(self, group: zarr.Group, name: str) -> np.ndarray:
        """One whole variable, a chunk that does not decode refused naming it."""
        with self._decoding(name):
            return np.asarray(group[name][...])

    @contextmanager
    def _decoding(self, name: str) -> Iterator[None]:
        """Reading or writing variable ``name``: a chunk that does not decode (or the
        variable gone) is refused naming the variable."""
        try:
            yield
        except _DAMAGE as err:
            raise SweepStoreError(
                f"{self.zarr_path}: variable {name!r} is damaged ({type(err).__name__}: {err}); "
                f"{_DAMAGED}"
            ) from None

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
        """Write one finished scenario to the journal (atomically, synced to disk), marked
        with the sweep's fingerprint.

        Parameters
        ----------
        scenario : dict
            Its record, as :func:`~turbine_sym.sweeps.runner.run_scenario` returns it
            (``index``, :data:`SCALARS` and :data:`TRAJECTORIES`).
        """
        arrays = {name: np.asarray(scenario[name]) for name in (*SCALARS, *TRAJECTORIES)}
        fingerprint = np.str_(self.read_record()["fingerprint"])
        atomic_write(
            self.journal / f"{int(scenario['index'])}.npz",
            lambda stream: np.savez(
                stream, index=np.int64(scenario["index"]), fingerprint=fingerprint, **arrays
            ),
        )

    def journal_entries(self) -> dict[int, dict]:
        """The journal files, by scenario index (temporary files are skipped).

        Returns
        -------
        dict
            Scenario index -> its record (``index``, :data:`SCALARS`, :data:`TRAJECTORIES`).

        Raises
        ------
        SweepStoreError
            For a journal file that is damaged (truncated, unreadable, incomplete) or of
            another sweep (its fingerprint), naming the file.
        """
        entries: dict[int, dict] = {}
        if not self.journal.is_dir():
            return entries
        record = self.read_record()
        names = {"index", "fingerprint", *SCALARS, *TRAJECTORIES}
        for path in sorted(self.journal.glob("[0-9]*.npz")):
            try:
                with np.load(path, allow_pickle=False) as data:
                    entry = {k: data[k][()] for k in data.files}
            except FileNotFoundError:  # merged and removed meanwhile by the writing sweep
                continue
            except _DAMAGE as err:
                raise SweepStoreError(
                    f"{path}: expected a complete journal entry, found a damaged file ({err}); "
                    "entries are renamed into place only when complete, so it was damaged "
                    "since: remove it to run that scenario again"
                ) from None
            if set(entry) != names:
                raise SweepStoreError(
                    f"{path}: expected a journal entry of {', '.join(sorted(names))}, found "
                    f"{', '.join(sorted(entry))}; remove it to run that scenario again"
                )
            if str(entry["fingerprint"]) != record["fingerprint"]:
                raise SweepStoreError(
                    f"{path}: a journal entry of another sweep (fingerprint "
                    f"{str(entry['fingerprint'])[:12]}..., this sweep's is "
                    f"{record['fingerprint'][:12]}...); a sweep never merges it: remove it or "
                    "use another --out folder"
                )
            index = int(entry["index"])
            lengths = {np.shape(entry[name]) for name in TRAJECTORIES}
            size = math.prod(record["shape"])
            if path.stem != str(index) or index >= size or lengths != {(len(record["time"]),)}:
                raise SweepStoreError(
                    f"{path}: expected scenario {path.stem} (of {size}) with "
                    f"{len(record['time'])} times, found scenario {index} with "
                    f"{sorted(lengths)}; remove it to run that scenario again"
                )
            entries[index] = entry
        return entries

    def done(self) -> np.ndarray:
        """The finished scenarios, merged or in the journal.

        Returns
        -------
        numpy.ndarray
            Their flat indices (C order over the grid), sorted.

        Raises
        ------
        SweepStoreError
            If the arrays lost a chunk holding finished scenarios, or a journal file is
            damaged or of another sweep.
        """
        with self._opened("r") as group:
            merged = np.flatnonzero(self._done(group).ravel())
        return np.union1d(merged, np.fromiter(self.journal_entries(), dtype=np.int64))

    def statuses(self) -> dict[str, int]:
        """How the finished scenarios (merged or in the journal) ended.

        Returns
        -------
        dict
            Status -> number of finished scenarios with it.

        Raises
        ------
        SweepStoreError
            As :meth:`done`, or if ``status`` has a damaged chunk.
        """
        with self._opened("r") as group:
            done = self._done(group)
            status = self._read(group, "status")
        for index, entry in self.journal_entries().items():
            at = np.unravel_index(index, done.shape)
            status[at], done[at] = str(entry["status"]), True
        return dict(Counter(status[done].tolist()))

    def merge(self) -> int:
        """Merge the journal into the arrays: values, then the done flags, then remove the
        journal files.

        Returns
        -------
        int
            The number of scenarios merged.

        Raises
        ------
        SweepStoreError
            As :meth:`done`, or if a chunk to write into does not decode.
        """
        entries = self.journal_entries()
        if not entries:
            return 0
        with self._opened("r+") as group:
            shape = self._done(group).shape
            order = np.array(sorted(entries))
            position = np.unravel_index(order, shape)
            n_time = group["time"].shape[0]
            where = (*(p[:, None] for p in position), np.arange(n_time)[None, :])
            values = {
                **{
                    name: (position, np.array([entries[i][name] for i in order], dtype=dtype))
                    for name, (dtype, _, _, _) in SCALARS.items()
                },
                **{
                    name: (where, np.stack([entries[i][name] for i in order]))
                    for name in TRAJECTORIES
                },
                "done": (position, True),
            }
            for name, (at, value) in values.items():
                with self._decoding(name):
                    group[name].vindex[at] = value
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
        "units": config.units(),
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


def open_sweep(folder: str | Path) -> xarray.Dataset:
    """The results of the sweep in ``folder``, finished or not, as an ``xarray.Dataset``.

    One dimension per swept field (named as the field, with its ``units``) and ``time`` (s)
    for the trajectories; variables :data:`~turbine_sym.sweeps.variables.SCALARS`,
    :data:`~turbine_sym.sweeps.variables.TRAJECTORIES` and ``done``. Scenarios not finished
    yet have ``status == "pending"`` and NaN values. The configuration is in
    ``attrs["sweep"]`` (JSON). Text is fixed-width NumPy strings and nothing has a fill
    value, so ``to_netcdf`` writes it (the scipy engine included) and ``xarray.open_dataset``
    reads it back equal. Read while a sweep writes, it shows what was finished when it was
    read (a batch merged in between may be missed: read again).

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
        If the folder is not a sweep store, or it is damaged: a chunk holding finished
        scenarios lost or undecodable (naming the variable), a journal file damaged or of
        another sweep (naming the file).
    """
    import xarray

    store = SweepStore(folder)
    record = store.read_record()
    names = (*record["dims"], "time", *SCALARS, *TRAJECTORIES, "done")
    with store._opened("r") as group:
        done = store._done(group)
        data = {name: store._read(group, name) for name in names}
        attrs = {name: _attributes(group[name]) for name in names}
        dims = {name: group[name].attrs["_ARRAY_DIMENSIONS"] for name in names}
    data["done"] = done
    for index, entry in store.journal_entries().items():
        at = np.unravel_index(index, done.shape)
        for name in (*SCALARS, *TRAJECTORIES):
            data[name][at] = entry[name]
        data["done"][at] = True
    pending = ~data["done"]
    for name, (_, value, _, _) in SCALARS.items():
        data[name][pending] = value
    for name in TRAJECTORIES:
        data[name][pending] = np.nan
    for name, values in data.items():
        if values.dtype.kind in "OT":  # variable-length text as fixed-width (netCDF writes it)
            data[name] = np.asarray(values.tolist(), dtype=str).reshape(values.shape)
    coordinates = (*record["dims"], "time")
    return xarray.Dataset(
        {name: (dims[name], data[name], attrs[name]) for name in names if name not in coordinates},
        coords={name: (name, data[name], attrs[name]) for name in coordinates},
        attrs={"sweep": json.dumps(record), "turbine": record["turbine"]},
    )


def _attributes(array: zarr.Array) -> dict[str, object]:
    """An array's attributes without Zarr's own ``_ARRAY_DIMENSIONS``."""
    return {k: v for k, v in array.attrs.items() if k != "_ARRAY_DIMENSIONS"}
