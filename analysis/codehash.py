"""Content hashes of the code that decides a LAMMPS job's result.

A job's result follows from its inputs and parameters, and from three kinds of code:

- the LAMMPS input scripts it reads: its own ``in.<job>`` and every script that one includes
  (``include ${inputs}/<name>``), plus the ones the Python driver includes itself
  (:data:`JOB_SCRIPTS`);
- the plugin: its sources (``plugin/*.cpp``, ``*.h``, ``CMakeLists.txt``, ``cmake/*``) and the
  version of the LAMMPS they are built against. Not the library binary: it differs between
  compilers and machines for the same physics;
- the Python that drives a run and decides where it stops: by an explicit version,
  :data:`DRIVER_VERSION` (docs/campaign.md, "Results that follow the code"). A comment or a
  refactor changes no result and reruns nothing; a change of the stop rule or the
  steady-state estimator bumps the version, and a test that pins the estimator's verdicts
  on a fixed series fails until it is bumped.

Each LAMMPS rule has the hash of its job as a param (Snakemake reruns a job whose params
changed), and the job records it in its checkpoint signature and its HDF5 attributes. Only
the standard library is imported: the Snakefile imports this module at every start.
"""

from __future__ import annotations

import hashlib
import re
from importlib import metadata
from pathlib import Path

#: The scripts each job reads besides those its scripts include: the quasi-static driver
#: includes the relaxation's set-up and step itself (analysis/jobs.py, run_quasistatic).
JOB_SCRIPTS = {
    "compress": ("in.compress",),
    "statics": ("in.statics",),
    "quasistatic": ("in.quasistatic", "relax_setup.lmp", "relax_step.lmp"),
    "shear": ("in.shear",),
}

#: Bumped by hand when the Python that drives the LAMMPS runs or decides where they stop
#: changes a result (analysis/jobs.py, analysis/stoprule.py and the estimator of
#: analysis/steady.py, analysis/runtime.py's chunks and integrator choice);
#: tests/analysis/test_steady.py pins the stop rule's verdict to it.
DRIVER_VERSION = 3

_INCLUDE = re.compile(r"\$\{inputs\}/([A-Za-z0-9_.-]+)")
_PLUGIN_SOURCES = ("*.cpp", "*.h", "CMakeLists.txt", "cmake/*")


def scripts_of(job: str, inputs: Path) -> list[str]:
    """The input scripts job ``job`` reads, sorted: its own and everything they include."""
    pending = list(JOB_SCRIPTS[job])
    found: set[str] = set()
    while pending:
        name = pending.pop()
        if name in found:
            continue
        found.add(name)
        path = inputs / name
        if not path.is_file():
            raise FileNotFoundError(f"LAMMPS input script {name} of job {job} not found in "
                                    f"{inputs}")
        pending += _INCLUDE.findall(path.read_text())
    return sorted(found)


def plugin_files(plugin: Path) -> list[Path]:
    """The plugin's source files, sorted by their path relative to ``plugin``."""
    files = {path for pattern in _PLUGIN_SOURCES for path in plugin.glob(pattern)
             if path.is_file()}
    return sorted(files, key=lambda path: path.relative_to(plugin).as_posix())


def lammps_version() -> str:
    """The version of the LAMMPS package the plugin is built against."""
    try:
        return metadata.version("lammps")
    except metadata.PackageNotFoundError:
        return "not installed"


def _digest(parts: list[tuple[str, bytes]]) -> str:
    digest = hashlib.sha256()
    for name, content in parts:
        digest.update(f"{name}\0{len(content)}\0".encode())
        digest.update(content)
    return digest.hexdigest()[:16]


def job_code_hash(job: str, root: Path) -> str:
    """The hash of the code that decides the result of LAMMPS job ``job``.

    Parameters
    ----------
    job
        One of :data:`JOB_SCRIPTS`: compress, statics, quasistatic, shear.
    root
        The project folder holding ``lammps_inputs/`` and ``plugin/`` (the Snakefile's).

    Returns
    -------
    str
        16 hex digits of a SHA-256 over the job's scripts (by name and content), the plugin's
        sources, the LAMMPS version and :data:`DRIVER_VERSION`.
    """
    inputs, plugin = root / "lammps_inputs", root / "plugin"
    parts = [(f"lammps_inputs/{name}", (inputs / name).read_bytes())
             for name in scripts_of(job, inputs)]
    parts += [(f"plugin/{path.relative_to(plugin).as_posix()}", path.read_bytes())
              for path in plugin_files(plugin)]
    parts += [("lammps", lammps_version().encode()), ("driver", str(DRIVER_VERSION).encode())]
    return _digest(parts)
