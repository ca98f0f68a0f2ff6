"""Locate the SPG LAMMPS plugin and open LAMMPS instances that have it loaded.

The PyPI ``lammps`` wheel links ``liblammps.so`` against ``libmpi.so.12`` of the
PyPI ``mpich`` wheel but does not put that library on the loader path: its
``lmp`` launcher sets ``LD_LIBRARY_PATH`` itself, while ``import lammps`` fails.
:func:`preload_mpi` solves this once for every Python caller by loading the MPI
library globally before ``lammps`` is imported.
"""

from __future__ import annotations

import ctypes
import os
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import lammps as lammps_module

PLUGIN_NAME = "spgplugin.so"


class PluginNotBuiltError(FileNotFoundError):
    """The plugin shared object has not been built (run ``make plugin``)."""


def repo_root() -> Path:
    """The repository this package is installed from (editable install)."""
    return Path(__file__).resolve().parent.parent


def plugin_dir() -> str:
    """Folder holding ``spgplugin.so``; the ``lammps.plugins`` entry point.

    ``SPG_PLUGIN_DIR`` overrides the default ``<repo>/build/plugin``.
    """
    return os.environ.get("SPG_PLUGIN_DIR", str(repo_root() / "build" / "plugin"))


def plugin_path() -> Path:
    """Path of the built plugin; raises :class:`PluginNotBuiltError` if absent."""
    path = Path(plugin_dir()) / PLUGIN_NAME
    if not path.is_file():
        raise PluginNotBuiltError(f"SPG plugin not found at {path}: build it with 'make plugin'")
    return path


def mpi_library_dir() -> Path:
    """Folder of ``libmpi.so.12`` shipped by the PyPI ``mpich`` wheel."""
    for file in metadata.files("mpich") or []:
        if file.name.startswith("libmpi.so"):
            return Path(file.locate()).resolve().parent
    raise FileNotFoundError("libmpi.so of the PyPI 'mpich' package not found")


_mpi_handle: ctypes.CDLL | None = None


def preload_mpi() -> None:
    """Load libmpi with RTLD_GLOBAL so that ``import lammps`` resolves it."""
    global _mpi_handle
    if _mpi_handle is None:
        _mpi_handle = ctypes.CDLL(str(mpi_library_dir() / "libmpi.so.12"), mode=ctypes.RTLD_GLOBAL)


def open_lammps(args: list[str] | None = None) -> lammps_module.lammps:
    """A LAMMPS instance with the SPG plugin loaded.

    Parameters
    ----------
    args
        Command-line arguments; defaults to no screen output and no log file.
    """
    preload_mpi()
    import lammps

    lmp = lammps.lammps(cmdargs=args if args is not None else ["-screen", "none", "-log", "none"])
    lmp.command(f"plugin load {plugin_path()}")
    return lmp
