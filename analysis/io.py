"""Reading and writing the project's file formats: the results' writers and readers.

Others touch the file system for their own jobs: runtime.py and checkpoint.py read a run's
modulus, previous run and manifest (checkpoint.py writes the manifest through here),
codehash.py reads the sources, launcher.py writes the job log, progress.py the progress
file and summary.py the report.

Formats
-------
- LAMMPS text time series written by ``fix ave/time ... file`` or ``fix print ... file``
  (:func:`read_lammps_columns`).
- LAMMPS ``dump local`` (contacts, :func:`read_dump_local`, :func:`read_contacts`).
- HDF5 time series of one run, one dataset per column with its unit (:func:`write_timeseries`,
  :func:`read_timeseries`).
- LAMMPS data files of sphere packings (:func:`write_lammps_data`, :func:`read_lammps_data`)
  and the deformation table of ``in.statics`` (:func:`read_statics_protocol`).
- JSON, CSV tables and figures (PNG + PDF).

Every writer is atomic and durable: it writes a temporary file in the destination folder, syncs
it to disk, moves it into place with :func:`os.replace` and syncs the folder, so an interrupted
job never leaves a half-written output behind, and a lost node none that is named but empty.
"""

from __future__ import annotations

import errno
import json
import os
import re
import tempfile
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import h5py
import numpy as np

from analysis.errors import FileFormatError

if TYPE_CHECKING:
    import pandas as pd
# pandas is imported where a DataFrame is made: the LAMMPS jobs, which read and write their
# series as numpy columns (read_lammps_arrays, write_timeseries), start 0.5 s faster without it

PathLike = str | os.PathLike[str]

#: Units of the standard time-series columns (R = 1, E* = 1, eta_s = 1).
DEFAULT_UNITS: Mapping[str, str] = {
    "TimeStep": "1",
    "step": "1",
    "strain": "1",
    "time": "eta_s/E*",
    "sigma_xx": "E*",
    "sigma_yy": "E*",
    "sigma_zz": "E*",
    "sigma_xy": "E*",
    "sigma_xz": "E*",
    "sigma_yz": "E*",
    "sigma": "E*",
    "N1": "E*",
    "N2": "E*",
    "pressure": "E*",
    "energy": "E* R^3",
    "Z": "1",
    "eps": "1",
    "rate": "E*/eta_s",
}

#: Column names accepted as the time-step column of a LAMMPS time series.
STEP_COLUMNS: tuple[str, ...] = ("TimeStep", "Timestep", "timestep", "Step", "step")

_PREFIXES = ("v_", "c_", "f_")


# --------------------------------------------------------------------------------------------
# Atomic writes
# --------------------------------------------------------------------------------------------


def fsync_file(path: PathLike) -> None:
    """Flush the file ``path`` (written and closed by anyone, LAMMPS or HDF5) to disk."""
    with open(path, "rb") as handle:
        os.fsync(handle.fileno())


def fsync_dir(path: PathLike) -> None:
    """Flush the folder ``path`` to disk: its entries as they are now, after a rename, a new
    file or a deletion (a rename is durable only once its folder is synced). File systems
    that cannot sync a folder (EINVAL) are skipped."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError as error:
        if error.errno not in (errno.EINVAL, errno.ENOTSUP):
            raise
    finally:
        os.close(fd)


@contextmanager
def _atomic_path(path: PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; if the block succeeds, sync it, move it onto
    ``path`` and sync the folder."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        fsync_file(tmp_path)  # on disk before the rename: a lost node leaves the old file
        os.replace(tmp_path, target)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    fsync_dir(target.parent)  # the rename itself on disk


def _atomic_text(path: PathLike, write: Callable[[IO[str]], None]) -> Path:
    with _atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as handle:
            write(handle)
    return Path(path)


def write_text(path: PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temporary file, synced, renamed)."""
    return _atomic_text(path, lambda handle: handle.write(text))


# --------------------------------------------------------------------------------------------
# LAMMPS text time series
# --------------------------------------------------------------------------------------------


def _clean_name(name: str) -> str:
    for prefix in _PREFIXES:
        if name.startswith(prefix) and len(name) > len(prefix):
            return name[len(prefix) :]
    return name


def _parse_row(fields: list[str], n_columns: int) -> list[float] | None:
    if len(fields) != n_columns:
        return None
    try:
        return [float(f) for f in fields]
    except ValueError:
        return None


def read_lammps_columns(path: PathLike, step_column: str | None = None) -> pd.DataFrame:
    """:func:`read_lammps_arrays` as a DataFrame, index 0..n-1."""
    import pandas as pd

    return pd.DataFrame(read_lammps_arrays(path, step_column))


def read_lammps_arrays(path: PathLike, step_column: str | None = None) -> dict[str, np.ndarray]:
    """Read a LAMMPS ``fix ave/time`` / ``fix print`` text time series.

    The file holds ``#`` comment lines and rows of numbers. The last comment line before the
    first row names the columns, e.g. ``# TimeStep v_strain v_time v_sigma_xx``; a leading
    ``v_``, ``c_`` or ``f_`` is stripped from each name (``v_strain`` -> ``strain``,
    ``c_p[1]`` -> ``p[1]``).

    Restarts and crashes are handled as follows:

    - a run continued with ``append`` may repeat the header and the time steps since the
      restart: for a time step present more than once the **last** row wins, and rows are
      sorted by step;
    - a row cut short by a crash is dropped: the last line when the file does not end with a
      newline, and a malformed row (wrong number of fields, text glued to a header) that ends a
      write session, i.e. that is followed by a comment line, by the end of the file or by a
      row whose step does not exceed the step before it (a restart). A malformed row anywhere
      else is an error.

    Parameters
    ----------
    path
        The text file.
    step_column
        Name (after prefix stripping) of the time-step column; by default the first column
        whose name is one of :data:`STEP_COLUMNS`, else the first column.

    Returns
    -------
    dict of str to numpy.ndarray
        One column per named field in the file's order, float64 except the step column
        (int64), rows sorted by step.

    Raises
    ------
    FileFormatError
        No header, a later header naming other columns, a malformed row inside a block of
        data, or an unknown ``step_column``.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8", errors="replace")
    lines = text.split("\n")
    lines.pop()  # "" after the final newline, or a last line cut short: dropped either way
    columns: list[str] | None = None
    step_index = 0
    last_comment: list[str] = []
    rows: list[list[float]] = []
    pending_bad: int | None = None  # line number of a malformed row awaiting a boundary
    for number, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line:
            continue
        if "#" in line:
            pending_bad = None  # whatever came before a comment ended a session
            names = [_clean_name(n) for n in line.partition("#")[2].split()]
            if not names:
                continue
            last_comment = names
            if columns is not None and names != columns and names[0] in STEP_COLUMNS:
                raise FileFormatError(
                    path, f"header names {names}, earlier header {columns}", number
                )
            continue
        if columns is None:
            if not last_comment:
                raise FileFormatError(path, "data before any '#' header line", number)
            columns = last_comment
            if step_column is None:
                step_column = next((c for c in columns if c in STEP_COLUMNS), columns[0])
            elif step_column not in columns:
                raise FileFormatError(path, f"no column {step_column!r} among {columns}")
            step_index = columns.index(step_column)
        row = _parse_row(line.split(), len(columns))
        if row is None:
            if pending_bad is not None:
                raise FileFormatError(path, "malformed row inside a block of data", pending_bad)
            pending_bad = number
            continue
        if pending_bad is not None:
            if rows and row[step_index] > rows[-1][step_index]:
                raise FileFormatError(path, "malformed row inside a block of data", pending_bad)
            pending_bad = None
        rows.append(row)
    if columns is None:
        if not last_comment:
            raise FileFormatError(path, "no '#' header line naming the columns")
        columns = last_comment
        step_column = step_column or next((c for c in columns if c in STEP_COLUMNS), columns[0])
    if step_column not in columns:
        raise FileFormatError(path, f"no column {step_column!r} among {columns}")
    table = np.asarray(rows, dtype=float).reshape(-1, len(columns))
    steps = table[:, columns.index(step_column)].round().astype(np.int64)
    # the last row of each step (np.unique on the reversed steps finds the first), by step
    _, last_from_end = np.unique(steps[::-1], return_index=True)
    keep = steps.size - 1 - last_from_end
    out = {name: table[keep, k] for k, name in enumerate(columns)}
    out[step_column] = steps[keep]
    return out


# --------------------------------------------------------------------------------------------
# HDF5 time series
# --------------------------------------------------------------------------------------------


def _attr_value(value: Any) -> tuple[Any, bool]:
    """Return (value to store, stored-as-JSON flag) for one run attribute."""
    if isinstance(value, bool | np.bool_):
        return np.bool_(value), False
    if isinstance(value, int | float | str | np.integer | np.floating):
        return value, False
    return json.dumps(value, default=_json_default, sort_keys=True), True


def _from_attr(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_timeseries(
    path: PathLike,
    frame: pd.DataFrame | Mapping[str, np.ndarray],
    attrs: Mapping[str, Any],
    units: Mapping[str, str] | None = None,
) -> Path:
    """Write a run's time series to HDF5, one dataset per column.

    Layout: dataset ``/<column>`` (float64, or int64 for integer columns) with attribute
    ``units`` (e.g. ``"E*"``, ``"eta_s/E*"``, ``"1"``); file attributes hold ``attrs``.
    Scalars (int, float, str, bool) are stored as they are; anything else (nested dicts such as
    the config, lists, None) as a JSON string, and the file attribute ``json_attrs`` lists
    those keys so that :func:`read_timeseries` decodes them back. The column order is kept in
    the file attribute ``columns``. The write is atomic, and the file and its folder are
    synced to disk before it returns (a caller may then delete what it was made from).

    Parameters
    ----------
    path
        Destination ``.h5`` file.
    frame
        Columns such as strain, time, sigma_xx, sigma_yy, sigma_zz, sigma_xy, sigma_xz,
        sigma_yz, energy, Z, numeric only: a DataFrame or a mapping of name to array.
    attrs
        Run attributes: parameters, the config, software versions.
    units
        Units of columns not in :data:`DEFAULT_UNITS` (or overriding them).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        A column has no unit.
    FileFormatError
        An attribute name is reserved (``json_attrs``, ``columns``).
    """
    known = {**DEFAULT_UNITS, **(units or {})}
    columns = list(frame)
    for column in columns:
        if str(column) not in known:
            raise ValueError(
                f"no unit known for column {str(column)!r}; pass it in the 'units' mapping"
            )
    reserved = {"json_attrs", "columns"}
    clash = reserved.intersection(attrs)
    if clash:
        raise FileFormatError(path, f"attribute names {sorted(clash)} are reserved")
    with _atomic_path(path) as tmp:
        with h5py.File(tmp, "w", track_order=True) as handle:
            for column in columns:
                data = np.asarray(frame[column])
                if not np.issubdtype(data.dtype, np.integer):
                    data = data.astype(np.float64)
                dataset = handle.create_dataset(str(column), data=data)
                dataset.attrs["units"] = known[str(column)]
            json_keys = []
            for key, value in attrs.items():
                stored, as_json = _attr_value(value)
                handle.attrs[key] = stored
                if as_json:
                    json_keys.append(key)
            handle.attrs["json_attrs"] = json.dumps(json_keys)
            handle.attrs["columns"] = json.dumps([str(c) for c in columns])
    return Path(path)


def read_timeseries(path: PathLike) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a time series written by :func:`write_timeseries`.

    Returns
    -------
    frame : pandas.DataFrame
        The columns in their written order; ``frame.attrs["units"]`` maps column -> unit.
    attrs : dict
        The run attributes, JSON-encoded ones decoded back to Python objects.
    """
    with h5py.File(path, "r") as handle:
        raw_attrs = {key: _from_attr(value) for key, value in handle.attrs.items()}
        order = json.loads(raw_attrs.pop("columns", "[]")) or list(handle.keys())
        json_keys = set(json.loads(raw_attrs.pop("json_attrs", "[]")))
        data = {name: handle[name][()] for name in order}
        units = {name: _from_attr(handle[name].attrs.get("units", "")) for name in order}
    attrs = {
        key: json.loads(value) if key in json_keys else value for key, value in raw_attrs.items()
    }
    import pandas as pd

    frame = pd.DataFrame(data, columns=order)
    frame.attrs["units"] = units
    return frame, attrs


# --------------------------------------------------------------------------------------------
# JSON and CSV
# --------------------------------------------------------------------------------------------


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def read_json(path: PathLike) -> Any:
    """Read a JSON file."""
    with open(path, encoding="utf-8") as handle:
        return json.load(handle)


def write_json(path: PathLike, data: Any) -> Path:
    """Write ``data`` as indented JSON (numpy scalars and arrays converted), atomically."""

    def write(handle: IO[str]) -> None:
        json.dump(data, handle, indent=2, sort_keys=True, default=_json_default)
        handle.write("\n")

    return _atomic_text(path, write)


#: How missing values are spelled in the CSV tables (so that strings like "none" survive).
CSV_NA = "NaN"


def read_table(path: PathLike) -> pd.DataFrame:
    """Read a CSV table written by :func:`write_table`.

    Only the literal ``NaN`` (and an empty field) is read as missing, so labels such as
    ``none`` stay strings; columns holding only True/False come back as bool.
    """
    import pandas as pd

    return pd.read_csv(path, keep_default_na=False, na_values=[CSV_NA, ""])


def write_table(frame: pd.DataFrame, path: PathLike) -> Path:
    """Write ``frame`` as CSV without its index (missing values as ``NaN``), atomically."""
    return _atomic_text(path, lambda handle: frame.to_csv(handle, index=False, na_rep=CSV_NA))


def save_figure(fig: Any, stem: PathLike, dpi: int = 200) -> tuple[Path, Path]:
    """Save a matplotlib figure as ``<stem>.png`` and ``<stem>.pdf``, atomically.

    ``stem`` is extended, not suffix-replaced: ``fig_phi0.80`` gives ``fig_phi0.80.png``.

    Returns
    -------
    (pathlib.Path, pathlib.Path)
        The PNG and PDF paths.
    """
    stem = Path(stem)
    out = []
    for fmt in ("png", "pdf"):
        target = stem.with_name(f"{stem.name}.{fmt}")
        with _atomic_path(target) as tmp:
            fig.savefig(tmp, format=fmt, dpi=dpi, bbox_inches="tight")
        out.append(target)
    return out[0], out[1]


# --------------------------------------------------------------------------------------------
# LAMMPS dumps
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DumpLocalSnapshot:
    """One snapshot of a LAMMPS ``dump local``.

    Attributes
    ----------
    timestep : int
        The time step.
    frame : pandas.DataFrame
        One row per entry, columns named as in ``ITEM: ENTRIES`` (prefixes kept), float64.
    """

    timestep: int
    frame: pd.DataFrame


def _dump_snapshots(path: Path, count_item: str, data_item: str) -> Iterator[dict[str, Any]]:
    """Yield the complete snapshots of a LAMMPS dump as dicts of raw parts.

    A last line without its newline is dropped (it was being written); a snapshot with fewer
    lines than announced ends the iteration.
    """
    with open(path, encoding="utf-8", errors="replace") as handle:
        lines = handle.read().split("\n")
    lines.pop()
    i, n = 0, len(lines)
    while i < n:
        if not lines[i].startswith("ITEM: TIMESTEP"):
            i += 1
            continue
        snap: dict[str, Any] = {}
        try:
            snap["timestep"] = int(lines[i + 1].split()[0])
            i += 2
            while not lines[i].startswith(f"ITEM: {data_item}"):
                line = lines[i]
                if line.startswith("ITEM: TIMESTEP"):
                    return  # a header cut short
                if line.startswith(f"ITEM: {count_item}"):
                    snap["count"] = int(lines[i + 1].split()[0])
                    i += 2
                else:
                    i += 1
            columns = lines[i].split()[2:]
            count = snap["count"]
            body = lines[i + 1 : i + 1 + count]
            rows = [line.split() for line in body]
            if len(rows) < count or any(len(r) != len(columns) for r in rows):
                return
            snap["columns"] = columns
            snap["data"] = np.asarray(rows, dtype=float).reshape(-1, len(columns))
            i += 1 + count
        except (IndexError, KeyError, ValueError):
            return  # a truncated snapshot ends the file
        yield snap


def read_dump_local(path: PathLike) -> DumpLocalSnapshot:
    """The last complete snapshot of a LAMMPS ``dump local`` file.

    Format::

        ITEM: TIMESTEP
        1000
        ITEM: NUMBER OF ENTRIES
        523
        ITEM: BOX BOUNDS xy xz yz pp pp pp
        ...
        ITEM: ENTRIES c_1[1] c_1[2] c_2[1]
        1 17 0.013
        ...

    A snapshot cut short (fewer entry lines than announced) is ignored.

    Raises
    ------
    FileFormatError
        The file holds no complete snapshot.
    """
    path = Path(path)
    last = None
    for snap in _dump_snapshots(path, "NUMBER OF ENTRIES", "ENTRIES"):
        last = snap
    if last is None:
        raise FileFormatError(path, "no complete 'dump local' snapshot")
    import pandas as pd

    return DumpLocalSnapshot(
        timestep=last["timestep"], frame=pd.DataFrame(last["data"], columns=last["columns"])
    )


def read_contacts(path: PathLike, id_columns: tuple[int | str, int | str] = (0, 1)) -> np.ndarray:
    """Contact pairs of the last snapshot of a ``dump local`` of contacts.

    Parameters
    ----------
    path
        The dump (e.g. of ``compute property/local patom1 patom2``).
    id_columns
        The two columns holding the atom ids, by position or by name; default the first two.

    Returns
    -------
    numpy.ndarray
        Shape (M, 2), int64: the atom ids of each contact, as written.

    Raises
    ------
    FileFormatError
        No complete snapshot, an unknown column, or ids that are not integers.
    """
    snap = read_dump_local(path)
    frame = snap.frame
    picked = []
    for col in id_columns:
        if isinstance(col, str):
            if col not in frame.columns:
                raise FileFormatError(path, f"no column {col!r} among {list(frame.columns)}")
            picked.append(frame[col].to_numpy())
        else:
            if not 0 <= col < frame.shape[1]:
                raise FileFormatError(path, f"column index {col} out of range {frame.shape[1]}")
            picked.append(frame.iloc[:, col].to_numpy())
    pairs = np.column_stack(picked) if picked[0].size else np.empty((0, 2))
    if not np.all(pairs == np.round(pairs)):
        raise FileFormatError(path, "atom id columns hold non-integer values")
    return pairs.astype(np.int64).reshape(-1, 2)


# --------------------------------------------------------------------------------------------
# LAMMPS data files and the statics protocol
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Configuration:
    """Particles in a periodic triclinic box.

    Attributes
    ----------
    ids : ndarray of int, shape (N,)
    positions : ndarray, shape (N, 3)
    radii : ndarray, shape (N,)
    box : tuple
        (Lx, Ly, Lz, xy, xz, yz), the LAMMPS box edges and tilts.
    lo : tuple
        (xlo, ylo, zlo).
    """

    ids: np.ndarray
    positions: np.ndarray
    radii: np.ndarray
    box: tuple[float, float, float, float, float, float]
    lo: tuple[float, float, float]


def write_lammps_data(
    path: PathLike,
    positions: np.ndarray,
    radii: np.ndarray,
    box_length: float,
    comment: str = "SPG packing",
) -> Path:
    """Write a cubic periodic packing as a triclinic (zero tilt) data file, atomically.

    The box is triclinic from the start so that the shear runs can tilt it.
    Densities are 1, so masses are 4/3 pi R^3 (inertia plays no role in the model).
    """
    n = len(radii)
    lines = [
        f"# {comment}",
        "",
        f"{n} atoms",
        "1 atom types",
        "",
        f"0.0 {box_length:.17g} xlo xhi",
        f"0.0 {box_length:.17g} ylo yhi",
        f"0.0 {box_length:.17g} zlo zhi",
        "0.0 0.0 0.0 xy xz yz",
        "",
        "Atoms # sphere",
        "",
    ]
    lines += [
        f"{i + 1} 1 {2.0 * r:.17g} 1.0 {x:.17g} {y:.17g} {z:.17g}"
        for i, (r, (x, y, z)) in enumerate(zip(radii, positions, strict=True))
    ]
    return _atomic_text(path, lambda handle: handle.write("\n".join(lines) + "\n"))


def read_lammps_data(path: PathLike) -> Configuration:
    """Read a data file of ``atom_style sphere`` written by LAMMPS or :func:`write_lammps_data`."""
    lo = [0.0, 0.0, 0.0]
    hi = [0.0, 0.0, 0.0]
    tilt = [0.0, 0.0, 0.0]
    rows: list[list[float]] = []
    section = None
    with open(path) as handle:
        for raw in handle:
            line = raw.split("#")[0].strip()
            if not line:
                continue
            words = line.split()
            if words[-2:] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
                k = "xyz".index(words[-1][0])
                lo[k], hi[k] = float(words[0]), float(words[1])
            elif words[-3:] == ["xy", "xz", "yz"]:
                tilt = [float(w) for w in words[:3]]
            elif words[0][0].isalpha():
                section = words[0]
            elif section == "Atoms":
                rows.append([float(w) for w in words[:7]])
    data = np.array(rows)
    order = np.argsort(data[:, 0])
    data = data[order]
    lengths = [hi[k] - lo[k] for k in range(3)]
    return Configuration(
        ids=data[:, 0].astype(int),
        positions=data[:, 4:7],
        radii=0.5 * data[:, 2],
        box=(lengths[0], lengths[1], lengths[2], tilt[0], tilt[1], tilt[2]),
        lo=(lo[0], lo[1], lo[2]),
    )


@dataclass(frozen=True)
class StaticsProtocol:
    """The quasi-static deformations of one packing, as printed by ``in.statics``.

    Attributes
    ----------
    energy0 : float
        Elastic energy of the relaxed reference (E* R^3).
    volume : float
        Box volume (R^3).
    n_particles : int
    n_contacts : float
        Contacts counted by pair spg.
    sum_eps : float
        Sum of the dimensionless overlaps of those contacts.
    sigma_xy0 : float
        Residual shear stress of the reference (E*).
    stretch : dict
        Axis ("x", "y", "z") -> (delta (k,), energy (k,)).
    shear : tuple
        (gamma (k,), sigma_xy (k,)).
    dt_stable_fphi1 : float
        Stability bound of the overdamped time step in the packing at fphi = 1, 2 / (M
        lambda_max) (eta_s R^3 / (E* R^3)); NaN in files written before it was recorded.
    """

    energy0: float
    volume: float
    n_particles: int
    n_contacts: float
    sum_eps: float
    sigma_xy0: float
    stretch: dict[str, tuple[np.ndarray, np.ndarray]]
    shear: tuple[np.ndarray, np.ndarray]
    dt_stable_fphi1: float = float("nan")


def read_statics_protocol(path: PathLike) -> StaticsProtocol:
    """Read the table written by ``lammps_inputs/in.statics``."""
    reference = None
    stretch: dict[str, list[tuple[float, float]]] = {}
    shear: list[tuple[float, float]] = []
    dt_stable = float("nan")
    with open(path) as handle:
        for raw in handle:
            words = raw.split()
            if not words or words[0].startswith("#"):
                continue
            if words[0] == "reference":
                reference = [float(w) for w in words[2:8]]
            elif words[0].startswith("stretch_"):
                stretch.setdefault(words[0][-1], []).append((float(words[1]), float(words[2])))
            elif words[0] == "shear":
                shear.append((float(words[1]), float(words[2])))
            elif words[0] == "stability":
                dt_stable = float(words[2])
    if reference is None:
        raise FileFormatError(path, "no 'reference' line: the statics run did not finish")
    u0, volume, n, ncontact, sumeps, sxy0 = reference
    return StaticsProtocol(
        energy0=u0,
        volume=volume,
        n_particles=int(n),
        n_contacts=ncontact,
        sum_eps=sumeps,
        sigma_xy0=sxy0,
        stretch={k: tuple(np.array(v).T) for k, v in stretch.items()},
        shear=tuple(np.array(shear).T) if shear else (np.empty(0), np.empty(0)),
        dt_stable_fphi1=dt_stable,
    )


@dataclass(frozen=True)
class ShearLog:
    """What the log of one ``in.shear`` run says about its cost.

    Attributes
    ----------
    dt : float
        Time step (eta_s/E*).
    loop_seconds : float
        Wall time of the MD loops, summed over the run's chunks (s).
    steps : int
        Time steps run.
    atoms : int
        Particles.
    procs : int
        MPI ranks.
    """

    dt: float
    loop_seconds: float
    steps: int
    atoms: int
    procs: int


_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_DT = re.compile(r"^shear: time step (\S+) eta_s/E\*")


def read_shear_log(path: PathLike) -> ShearLog:
    """Time step and loop timings of a finished shear run's LAMMPS log."""
    dt = None
    seconds, steps, atoms, procs = 0.0, 0, 0, 1
    with open(path) as handle:
        for line in handle:
            if match := _DT.match(line):
                dt = float(match.group(1))
            elif match := _LOOP.match(line):
                seconds += float(match.group(1))
                procs = int(match.group(2))
                steps += int(match.group(3))
                atoms = int(match.group(4))
    if dt is None or steps == 0:
        raise FileFormatError(path, "no time step or no loop timing: not a finished shear run")
    return ShearLog(dt=dt, loop_seconds=seconds, steps=steps, atoms=atoms, procs=procs)
