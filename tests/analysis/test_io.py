"""Reading and writing: LAMMPS text series and dumps, HDF5, JSON, CSV, figures."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from analysis import io
from analysis.errors import FileFormatError

HEADER = "# Time-averaged data for fix stress\n# TimeStep v_strain v_time c_p[1] f_ext\n"


def _rows(steps: range) -> str:
    return "".join(f"{s} {s * 1e-3:.6g} {s * 0.01:.6g} {s * 2.0:.6g} {-s:.6g}\n" for s in steps)


def test_read_lammps_columns_names_and_types(tmp_path):
    path = tmp_path / "stress.txt"
    path.write_text(HEADER + _rows(range(0, 500, 100)))
    frame = io.read_lammps_columns(path)
    assert list(frame.columns) == ["TimeStep", "strain", "time", "p[1]", "ext"]
    assert frame["TimeStep"].dtype == np.int64
    np.testing.assert_allclose(frame["strain"], np.arange(0, 500, 100) * 1e-3)


def test_read_lammps_arrays_is_the_frame_as_numpy_columns(tmp_path):
    path = tmp_path / "stress.txt"
    # steps out of order and repeated: the last row of a step wins, rows by step
    path.write_text(HEADER + _rows(range(0, 600, 100)) + HEADER + "300 7 7 7 7\n200 8 8 8 8\n")
    arrays = io.read_lammps_arrays(path)
    frame = io.read_lammps_columns(path)
    assert list(arrays) == list(frame.columns)
    assert arrays["TimeStep"].dtype == np.int64 and arrays["strain"].dtype == np.float64
    assert arrays["TimeStep"].tolist() == [0, 100, 200, 300, 400, 500]
    assert arrays["strain"].tolist() == [0.0, 0.1, 8.0, 7.0, 0.4, 0.5]
    for name, values in arrays.items():
        np.testing.assert_array_equal(frame[name].to_numpy(), values)


def test_the_lammps_jobs_start_without_pandas_or_scipy():
    """The job path's imports (every LAMMPS job pays them): pandas costs 0.5 s a job."""
    code = ("import sys, analysis.jobs; heavy = sorted({m.split('.')[0] for m in sys.modules}"
            " & {'pandas', 'scipy', 'matplotlib'}); print(heavy); sys.exit(bool(heavy))")
    done = subprocess.run([sys.executable, "-c", code], cwd=Path(io.__file__).parents[1],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_restart_append_keeps_last_occurrence_sorted(tmp_path):
    path = tmp_path / "stress.txt"
    first = _rows(range(0, 600, 100))
    # the restarted run rewrites steps 300..500 with other values, then continues
    second = "".join(f"{s} 9 9 9 9\n" for s in range(300, 900, 100))
    path.write_text(HEADER + first + HEADER + second)
    frame = io.read_lammps_columns(path)
    assert frame["TimeStep"].tolist() == list(range(0, 900, 100))
    assert frame.loc[frame["TimeStep"] == 200, "strain"].item() == pytest.approx(0.2)
    assert (frame.loc[frame["TimeStep"] >= 300, "strain"] == 9).all()


@pytest.mark.parametrize(
    "tail",
    [
        "600 0.6 6",  # cut short, no newline
        "600 0.6 6 1200 -6",  # complete fields but no final newline: still being written
        "600 0.6 6\n",  # too few fields at the end of the file
    ],
)
def test_truncated_last_line_is_dropped(tmp_path, tail):
    path = tmp_path / "stress.txt"
    path.write_text(HEADER + _rows(range(0, 600, 100)) + tail)
    frame = io.read_lammps_columns(path)
    assert frame["TimeStep"].tolist() == list(range(0, 600, 100))


def test_truncated_row_before_restart_is_dropped(tmp_path):
    path = tmp_path / "stress.txt"
    crashed = _rows(range(0, 400, 100)) + "400 0.4 4"  # crash mid-line, then append
    restarted = HEADER + _rows(range(300, 700, 100))
    path.write_text(HEADER + crashed + restarted)
    frame = io.read_lammps_columns(path)
    assert frame["TimeStep"].tolist() == list(range(0, 700, 100))


def test_truncated_row_before_restart_without_header(tmp_path):
    path = tmp_path / "stress.txt"
    text = HEADER + _rows(range(0, 400, 100)) + "400 0.4\n" + _rows(range(300, 600, 100))
    path.write_text(text)
    frame = io.read_lammps_columns(path)
    assert frame["TimeStep"].tolist() == list(range(0, 600, 100))


def test_malformed_row_inside_block_is_an_error(tmp_path):
    path = tmp_path / "stress.txt"
    path.write_text(HEADER + _rows(range(0, 300, 100)) + "x y\n" + _rows(range(300, 500, 100)))
    with pytest.raises(FileFormatError) as info:
        io.read_lammps_columns(path)
    assert info.value.line == 6


@pytest.mark.parametrize(
    "text",
    ["1 2 3\n", "# TimeStep v_a\n1 2\n# TimeStep v_b\n2 3\n"],
    ids=["no-header", "changed-header"],
)
def test_bad_headers(tmp_path, text):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(FileFormatError):
        io.read_lammps_columns(path)


def test_fix_print_title_without_step_column(tmp_path):
    path = tmp_path / "print.txt"
    path.write_text("# strain sigma\n0.1 1\n0.2 2\n")
    frame = io.read_lammps_columns(path)
    assert list(frame.columns) == ["strain", "sigma"]


def test_header_only_gives_empty_frame(tmp_path):
    path = tmp_path / "empty.txt"
    path.write_text(HEADER)
    frame = io.read_lammps_columns(path)
    assert frame.empty and "strain" in frame.columns


def _series(rng: np.random.Generator, n: int = 50) -> pd.DataFrame:
    strain = np.linspace(0, 10, n)
    data = {"TimeStep": np.arange(n, dtype=np.int64) * 100, "strain": strain,
            "time": strain / 1e-3}
    for c in ("xx", "yy", "zz", "xy", "xz", "yz"):
        data[f"sigma_{c}"] = rng.normal(size=n)
    data["energy"] = rng.random(n)
    data["Z"] = 6 + rng.random(n)
    return pd.DataFrame(data)


def test_timeseries_roundtrip(tmp_path, rng):
    frame = _series(rng)
    attrs = {
        "phi": 0.8,
        "law": "power1.5",
        "seed": 3,
        "ordered": False,
        "config": {"shear": {"rates": [1e-3, 1e-2]}, "name": "tiny"},
        "versions": {"lammps": "2025.7.22", "numpy": np.__version__},
        "note": None,
        "long": "x" * 100_000,  # larger than HDF5's compact attribute storage
    }
    path = tmp_path / "run" / "stress.h5"
    io.write_timeseries(path, frame, attrs)
    back, back_attrs = io.read_timeseries(path)
    pd.testing.assert_frame_equal(back, frame)
    assert back_attrs == attrs
    assert isinstance(back_attrs["ordered"], bool)
    assert back.attrs["units"]["sigma_xy"] == "E*"
    assert back.attrs["units"]["time"] == "eta_s/E*"
    assert back.attrs["units"]["Z"] == "1"
    assert back["TimeStep"].dtype == np.int64
    assert not list(path.parent.glob("*.tmp"))


@pytest.fixture
def disk_events(monkeypatch) -> list[tuple[str, ...]]:
    """The fsync (of the real path behind the descriptor) and os.replace calls, in order."""
    events: list[tuple[str, ...]] = []
    fsync, replace = os.fsync, os.replace

    def traced_fsync(fd: int) -> None:
        events.append(("fsync", os.path.realpath(f"/proc/self/fd/{fd}")))
        fsync(fd)

    def traced_replace(source, target) -> None:
        events.append(("replace", os.path.realpath(source), os.path.realpath(target)))
        replace(source, target)

    monkeypatch.setattr(os, "fsync", traced_fsync)
    monkeypatch.setattr(os, "replace", traced_replace)
    return events


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc/self/fd")
@pytest.mark.parametrize("writer", ["timeseries", "text", "figure"])
def test_writes_are_synced_before_and_after_their_rename(tmp_path, rng, disk_events, writer):
    """The temporary file is on disk before it replaces the target, and the rename is on disk
    (the folder synced) before the writer returns: the HDF5 series may then be the only copy
    of a run whose checkpoint is removed."""
    folder = tmp_path / "run"
    if writer == "timeseries":
        io.write_timeseries(folder / "stress.h5", _series(rng), {"law": "power1.5"})
    elif writer == "text":
        io.write_text(folder / "checkpoint.json", "{}")
    else:
        fig = Figure()
        fig.subplots().plot([0, 1], [0, 1])
        io.save_figure(fig, folder / "fig")
    renames = [event for event in disk_events if event[0] == "replace"]
    assert renames
    for rename in renames:
        at = disk_events.index(rename)
        assert ("fsync", rename[1]) in disk_events[:at]  # the data, before the rename
        assert ("fsync", os.path.realpath(folder)) in disk_events[at + 1:]  # the rename


def test_timeseries_unknown_column_needs_unit(tmp_path, rng):
    frame = _series(rng).assign(mystery=1.0)
    with pytest.raises(ValueError, match="no unit known for column 'mystery'"):
        io.write_timeseries(tmp_path / "x.h5", frame, {})
    assert not list(tmp_path.iterdir())
    io.write_timeseries(tmp_path / "x.h5", frame, {}, units={"mystery": "1"})
    assert io.read_timeseries(tmp_path / "x.h5")[0].attrs["units"]["mystery"] == "1"


def test_json_roundtrip(tmp_path):
    data = {"G": np.float64(0.1), "axes": np.array([1.0, 2.0]), "n": np.int64(3)}
    io.write_json(tmp_path / "a.json", data)
    assert io.read_json(tmp_path / "a.json") == {"G": 0.1, "axes": [1.0, 2.0], "n": 3}


def test_table_roundtrip_keeps_labels_and_nan(tmp_path):
    frame = pd.DataFrame(
        {
            "law": ["power1.5", "piecewise"],
            "nearfield": ["none", "ehd"],
            "mu": [0.0, 0.1],
            "sigma": [1.5, np.nan],
            "ordered": [True, False],
            "reason": ["", "too few points"],
        }
    )
    io.write_table(frame, tmp_path / "t.csv")
    back = io.read_table(tmp_path / "t.csv")
    assert back["nearfield"].tolist() == ["none", "ehd"]
    assert np.isnan(back["sigma"][1])
    assert back["ordered"].dtype == bool
    assert back["reason"].fillna("").tolist() == ["", "too few points"]


def test_save_figure_writes_png_and_pdf(tmp_path):
    fig = Figure()
    fig.subplots().plot([0, 1], [0, 1])
    png, pdf = io.save_figure(fig, tmp_path / "figs" / "fig_phi0.80")
    assert png.name == "fig_phi0.80.png" and pdf.name == "fig_phi0.80.pdf"
    assert png.read_bytes()[:4] == b"\x89PNG" and pdf.read_bytes()[:4] == b"%PDF"


def _dump_local(snapshots: list[tuple[int, list[tuple[int, int, float]]]]) -> str:
    out = []
    for step, rows in snapshots:
        out += [
            "ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ENTRIES", str(len(rows)),
            "ITEM: BOX BOUNDS xy xz yz pp pp pp",
            "0 10 1", "0 10 0", "0 10 0",
            "ITEM: ENTRIES c_1[1] c_1[2] c_2[1]",
        ]
        out += [f"{i} {j} {e}" for i, j, e in rows]
    return "\n".join(out) + "\n"


def test_read_contacts_last_snapshot(tmp_path):
    path = tmp_path / "contacts.dump"
    path.write_text(_dump_local([(0, [(1, 2, 0.1)]), (100, [(1, 3, 0.2), (2, 3, 0.3)])]))
    pairs = io.read_contacts(path)
    assert pairs.dtype == np.int64
    np.testing.assert_array_equal(pairs, [[1, 3], [2, 3]])
    assert io.read_dump_local(path).frame["c_2[1]"].tolist() == [0.2, 0.3]
    np.testing.assert_array_equal(io.read_contacts(path, ("c_1[2]", "c_1[1]")), [[3, 1], [3, 2]])


def test_read_contacts_ignores_truncated_snapshot(tmp_path):
    path = tmp_path / "contacts.dump"
    text = _dump_local([(0, [(1, 2, 0.1)]), (100, [(1, 3, 0.2), (2, 3, 0.3)])])
    path.write_text(text.rsplit("\n", 2)[0] + "\n")  # last entry line lost
    np.testing.assert_array_equal(io.read_contacts(path), [[1, 2]])


def test_read_contacts_empty_snapshot_and_errors(tmp_path):
    path = tmp_path / "contacts.dump"
    path.write_text(_dump_local([(5, [])]))
    assert io.read_contacts(path).shape == (0, 2)
    (tmp_path / "junk").write_text("nothing here\n")
    with pytest.raises(FileFormatError):
        io.read_contacts(tmp_path / "junk")
    path.write_text(_dump_local([(5, [(1, 2, 0.1)])]))
    with pytest.raises(FileFormatError):
        io.read_contacts(path, ("c_9", 1))


