"""Checkpoints of the long LAMMPS jobs: the last two restart files, each checked before use.

A run folder holds up to two restart files, ``restart.<step>.lmp``, and the manifest
``checkpoint.json`` that names them with their step, size and SHA-256 and the signature of the
run they belong to (:func:`analysis.jobs.signature`). The manifest is written last, atomically,
and a restart file it no longer names is deleted only after it: a job killed at any point leaves
a manifest whose files are whole. Each rename is made durable by syncing the folder.

A restart file is whole only if it ends, as it begins, with LAMMPS's magic string
(:data:`RESTART_MAGIC`): LAMMPS ignores the return value of the ``fclose`` that writes the end
of the file, so a full disk can leave it cut short without an error, and ``read_restart``
refuses it ("Incomplete or corrupted LAMMPS restart file"). :func:`record` refuses to register
such a file. A file that is not what its manifest entry says (truncated by a full disk or a
node lost while writing, emptied, missing) or not whole is passed over before LAMMPS starts:
the job resumes from the previous checkpoint, or starts afresh, and says so in its log.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

from analysis.io import fsync_dir, fsync_file, write_text

MANIFEST = "checkpoint.json"
SAMPLES = "samples.txt"
#: Checkpoints kept: the newest and the one before it, in case the newest is damaged.
KEPT = 2
#: What LAMMPS writes first and last in a restart file: MAGIC_STRING of src/lmprestart.h with
#: its terminating NUL (WriteRestart::magic_string); ReadRestart::check_eof_magic compares the
#: file's last bytes with it (format revision >= 1; the lammps 2025.7.22 wheel writes 3).
RESTART_MAGIC = b"LammpS RestartT\x00"


class IncompleteRestartError(RuntimeError):
    """A restart file that LAMMPS did not write to its end (:func:`record` refuses it)."""


@dataclass(frozen=True)
class Checkpoint:
    """One restart file of a run folder, as its manifest records it."""

    restart: str  # file name in the run folder
    step: int  # LAMMPS time step stored in the file
    size: int  # bytes
    sha256: str


def _digest(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def restart_fault(path: Path) -> str | None:
    """Why the restart file ``path`` is not whole, or None: it must begin and end with
    :data:`RESTART_MAGIC`, as LAMMPS writes it and ``read_restart`` checks it."""
    size = path.stat().st_size
    n = len(RESTART_MAGIC)
    if size < 2 * n:
        return f"{size} bytes, too short for a LAMMPS restart file"
    with path.open("rb") as handle:
        head = handle.read(n)
        handle.seek(-n, os.SEEK_END)
        tail = handle.read(n)
    if head != RESTART_MAGIC:
        return "not a LAMMPS restart file (no magic string at its start)"
    if tail != RESTART_MAGIC:
        return ("incomplete: it lacks the magic string LAMMPS writes at the end of a restart "
                "file (cut short while written, e.g. by a full disk)")
    return None


def _fault(outdir: Path, entry: Checkpoint) -> str | None:
    """Why ``entry`` cannot be resumed from, or None if its file is whole."""
    path = outdir / entry.restart
    if not path.is_file():
        return "missing"
    size = path.stat().st_size
    if size != entry.size:
        return f"{size} bytes where {entry.size} were written"
    if _digest(path) != entry.sha256:
        return "its content differs from what was written"
    # size and hash match what the manifest recorded, which a checkpoint recorded before this
    # check existed may have taken of a file already cut short
    return restart_fault(path)


def _read_manifest(outdir: Path) -> dict:
    try:
        manifest = json.loads((outdir / MANIFEST).read_text())
        manifest["checkpoints"] = [Checkpoint(**c) for c in manifest["checkpoints"]]
        return manifest
    except (OSError, ValueError, KeyError, TypeError):
        return {"signature": None, "checkpoints": []}


def usable(outdir: Path, signature: str,
           samples: str = SAMPLES) -> tuple[Checkpoint | None, list[str]]:
    """The newest whole checkpoint of the run with ``signature``, and a note per one passed over.

    Read-only, so that every MPI rank reaches the same answer before LAMMPS starts. Another
    run's checkpoints (another signature) are not this run's: none is usable, and this run's
    first checkpoint replaces them. Without the sample series (``samples``) no checkpoint is.
    """
    manifest = _read_manifest(outdir)
    if manifest["signature"] != signature:
        return None, []
    if not (outdir / samples).is_file():
        return None, [f"the samples of the checkpoints ({samples}) are missing"]
    notes = []
    for entry in reversed(manifest["checkpoints"]):
        fault = _fault(outdir, entry)
        if fault is None:
            return entry, notes
        notes.append(f"checkpoint {entry.restart} (step {entry.step}) is damaged: {fault}")
    return None, notes


def restart_name(step: int) -> str:
    """File name of the checkpoint at time step ``step``."""
    return f"restart.{step}.lmp"


def record(outdir: Path, signature: str, written: Path, step: int,
           keep: Checkpoint | None) -> Checkpoint:
    """Register the restart file ``written`` (just written by LAMMPS) as the newest checkpoint.

    Rank 0 only. ``keep`` is the checkpoint to keep beside it (the previous one of this run, if
    whole). The file is checked, synced and renamed to ``restart.<step>.lmp`` (the folder
    synced), the manifest replaced (and the folder synced), and only then the files it no
    longer names are deleted.

    Raises
    ------
    IncompleteRestartError
        ``written`` is not whole (:func:`restart_fault`): it is deleted, to free the space a
        full disk lacks, and the manifest is left as it was, naming the previous checkpoints.
    """
    fault = restart_fault(written)
    if fault is not None:
        written.unlink(missing_ok=True)
        raise IncompleteRestartError(
            f"the restart file {written} written at step {step} is {fault}: not recorded as a "
            f"checkpoint (a rerun resumes from the previous one, or starts afresh); is the disk "
            f"of {outdir} full?"
        )
    fsync_file(written)
    name = restart_name(step)
    os.replace(written, outdir / name)
    fsync_dir(outdir)  # the rename on disk before the manifest names the file
    entry = Checkpoint(name, step, (outdir / name).stat().st_size, _digest(outdir / name))
    entries = [c for c in [keep] if c is not None and c.restart != name][-(KEPT - 1):] + [entry]
    # synced, renamed onto the old manifest, and the folder synced (analysis.io.write_text)
    write_text(outdir / MANIFEST, json.dumps(
        {"signature": signature, "checkpoints": [asdict(c) for c in entries]}, indent=1))
    named = {c.restart for c in entries}
    for path in outdir.glob("restart.*.lmp"):
        if path.name not in named:
            path.unlink(missing_ok=True)
    return entry


def rewind_samples(path: Path, step: int) -> None:
    """Keep the comment lines and the whole rows of ``path`` up to time step ``step``.

    The rows a killed run wrote after its checkpoint (and a row cut off midway) go, so that
    the resumed run's rows follow the checkpoint's. Rank 0 only, before LAMMPS starts.
    """
    text = path.read_text()
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines.pop()
    kept = [line for line in lines
            if line.startswith("#") or not line.strip() or float(line.split()[0]) <= step]
    if len(kept) != len(lines) or not text.endswith("\n"):
        write_text(path, "".join(kept))


def remove(outdir: Path) -> None:
    """A finished run leaves no checkpoint: the manifest first, then the files it named.

    Before anything is deleted, every other file of the run folder (the finished run's outputs:
    ``final.data`` written by LAMMPS's ``write_data``, the HDF5 series) and the folder itself
    are synced to disk, so that a node lost now leaves either the checkpoint or the outputs.
    """
    checkpoint_files = {outdir / MANIFEST, outdir / SAMPLES, *outdir.glob("restart.*")}
    for path in sorted(outdir.iterdir()):
        if path.is_file() and path not in checkpoint_files:
            fsync_file(path)
    fsync_dir(outdir)
    (outdir / MANIFEST).unlink(missing_ok=True)
    for path in [*outdir.glob("restart.*"), outdir / SAMPLES]:
        path.unlink(missing_ok=True)
