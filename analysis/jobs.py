"""The LAMMPS jobs of the campaign, run by :mod:`analysis.launcher` in one LAMMPS process.

``python -m analysis.jobs JOB --input in.X --var NAME VALUE ... [options]`` (under ``mpirun -n
K`` on K ranks) drives LAMMPS through its Python module, with the SPG plugin loaded:

- ``compress`` runs its input file, then makes the packing mechanically stable: while the
  lowest non-trivial Hessian eigenvalue is negative (compute spg/elastic), it pushes the
  packing along that mode and relaxes it again, and writes the stable packing;
- ``statics`` runs its input file, then the linear-response elastic constants of the
  relaxed reference state (``--elastic``: a JSON record, :func:`analysis.elastic.to_record`);
- ``shear`` runs the set-up of ``in.shear`` and then the constant-rate shear in chunks of
  ``--chunk-strain``: after each chunk a checkpoint, a progress line and the stop rule
  (:func:`analysis.stoprule.steady_state` on sigma_xy); at the end the end state and the HDF5
  time series with the stop rule's verdict;
- ``quasistatic`` runs the set-up of ``in.quasistatic`` and then athermal quasi-static shear:
  affine tilt steps of ``dgamma`` (the tilt flipped by one box length when it passes half of
  it, as ``fix deform ... flip yes`` does), each followed by ``relax_step.lmp``; per step the
  stress tensor, energy, contacts, net force and relaxation iterations; checkpoints, progress
  and the stop rule every ``--chunk-strain``, and the HDF5 series at the end.

Checkpointed jobs keep their last two restart files, ``samples.txt`` and the manifest
``checkpoint.json`` in ``--outdir`` (:mod:`analysis.checkpoint`); a job resumes only a whole
checkpoint whose signature (the hash of its start file and of every argument) is its own. Every
shear chunk starts by reading the checkpoint just written, so a resumed job is the uninterrupted
one bit for bit, and it stops where the uninterrupted one would: the chunk boundaries are fixed
in strain and the rule sees the same samples.

A job that fails prints ``<describe> failed: <reason>`` (LAMMPS's ERROR message, or the Python
exception) and exits with status 1.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from analysis import checkpoint, elastic, runtime
from analysis.drops import stress_drops
from analysis.io import read_lammps_arrays, write_json, write_text, write_timeseries
from analysis.lammps_plugin import open_lammps
from analysis.provenance import software_versions
from analysis.stoprule import SteadyState, StopRule, steady_state

JOBS = ("compress", "statics", "shear", "quasistatic")

#: A run's series as named numpy columns (pandas would add 0.5 s to every job's start).
Columns = dict[str, np.ndarray]

#: Columns of a quasi-static series, one row per strain step (after its relaxation).
QUASISTATIC_COLUMNS = (
    "step", "strain", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy", "sigma_xz", "sigma_yz",
    "energy", "Z", "fnorm", "iterations",
)
QUASISTATIC_UNITS = {"fnorm": "E* R^2", "iterations": "1"}


class JobFailed(RuntimeError):
    """A LAMMPS job failed; the message is the reason."""


# --------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m analysis.jobs", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("job", choices=JOBS)
    parser.add_argument("--input", required=True, help="LAMMPS input file")
    parser.add_argument("--var", nargs="+", action="append", default=[],
                        metavar="NAME VALUE", help="LAMMPS index variable and its values"
                        " (repeatable)")
    parser.add_argument("--describe", default="LAMMPS job", help="the job, for messages")
    parser.add_argument("--outdir", help="run folder of a checkpointed job")
    parser.add_argument("--start", help="start file whose content is part of the signature")
    parser.add_argument("--h5", help="HDF5 time series to write (shear, quasistatic)")
    parser.add_argument("--attrs", default="{}",
                        help="JSON object of run attributes stored in the HDF5 file")
    parser.add_argument("--chunk-strain", type=float, default=1.0,
                        help="strain between checkpoints and stop-rule checks")
    StopRule.add_arguments(parser)
    parser.add_argument("--plan", help="JSON: what the run's plan is made from when the job "
                        "starts (shear: analysis.runtime.shear_plan; quasistatic: its chunks)")
    parser.add_argument("--elastic", help="statics: JSON record of the elastic constants")
    parser.add_argument("--rattler-contacts", type=int, default=4,
                        help="compress, statics: atoms with fewer contacts are rattlers")
    parser.add_argument("--code-hash", default="",
                        help="hash of the code that decides the result (analysis/codehash.py)")
    args = parser.parse_args(argv)
    if args.job in ("shear", "quasistatic"):
        if not (args.outdir and args.h5):
            parser.error(f"job {args.job} needs --outdir and --h5")
    if args.job == "statics" and not args.elastic:
        parser.error("job statics needs --elastic")
    return args


def make_plan(args: argparse.Namespace) -> list[list[str]]:
    """The run's plan from ``--plan``, made now that the files it reads exist (the statics'
    modulus, the previous rate's end state): sets ``args.chunk_strain`` and ``args.planned``
    (the HDF5 attributes of the plan) and returns the LAMMPS variables it sets."""
    args.planned = {}
    if not args.plan:
        return []
    request = json.loads(args.plan)
    if args.job == "quasistatic":
        args.chunk_strain = runtime.quasistatic_chunk_strain(**request)
        return []
    plan = runtime.shear_plan(**request)
    args.chunk_strain = plan.chunk_strain
    rate = format(plan.rate_estar, ".10g")
    args.planned = {"rate_Estar": float(rate), "G": plan.modulus,
                    "integrator": plan.integrator, "dt_factor": plan.dt_factor,
                    "dt_planned": plan.dt, "adapt_tol": plan.adapt_tol,
                    "expected_seconds": plan.seconds}
    return [
        ["rate", rate],
        ["integrator", plan.integrator],
        ["dt_factor", str(plan.dt_factor)],
        # the implicit and adaptive steps' (first) time step; euler's comes from LAMMPS
        ["dt", repr(plan.dt)],
        ["adapt_tol", str(plan.adapt_tol)],
        ["strain_restart", format(plan.chunk_strain, ".10g")],
    ]


def signature(args: argparse.Namespace) -> str:
    """Hash of the start file and of every argument, the plan and the code hash among them:
    a checkpoint belongs to this run of this code only."""
    digest = hashlib.sha256()
    if args.start:
        digest.update(Path(args.start).read_bytes())
    # args.rule is made from the stop-rule options, which are in already
    fields = {k: v for k, v in vars(args).items() if k not in ("describe", "rule")}
    digest.update(json.dumps(fields, sort_keys=True, default=str).encode())
    return digest.hexdigest()


# --------------------------------------------------------------------------------------------
# The LAMMPS session
# --------------------------------------------------------------------------------------------


class Session:
    """A LAMMPS instance with the plugin loaded; output to this process's standard output."""

    def __init__(self, variables: Sequence[Sequence[str]]) -> None:
        """``variables``: [name, value, ...] lists, as LAMMPS's ``-var`` takes them."""
        cmdargs = ["-log", "none", "-nocite"]
        for name, *values in variables:
            cmdargs += ["-var", name, *values]
        self.lmp = open_lammps(cmdargs)
        self.rank = int(self.lmp.extract_setting("world_rank"))

    def __call__(self, command: str) -> None:
        self.lmp.command(command)

    def file(self, path: str) -> None:
        self.lmp.file(path)

    def value(self, expression: str) -> float:
        """The value of a LAMMPS equal-style expression (collective: every rank calls it)."""
        self.lmp.command(f"variable launcher_tmp equal {expression}")
        return float(self.lmp.extract_variable("launcher_tmp"))

    def set(self, name: str, value: str) -> None:
        """Set the string variable ``name`` (replacing a ``-var`` one of the same name)."""
        self.lmp.command(f"variable {name} delete")
        self.lmp.command(f'variable {name} string "{value}"')

    def say(self, message: str) -> None:
        """A line in the log, through LAMMPS so that it keeps its place among LAMMPS's output."""
        self.lmp.command(f'print "{message}"')

    def barrier(self) -> None:
        """Every rank waits here: a reduction through LAMMPS (the job has no MPI of its own)."""
        self.value("count(all)")

    @property
    def step(self) -> int:
        return int(self.lmp.extract_global("ntimestep"))



class Checkpoints:
    """Writes a job's checkpoints (:mod:`analysis.checkpoint`): restart file, samples, manifest."""

    def __init__(self, session: Session, args: argparse.Namespace,
                 resumed: checkpoint.Checkpoint | None) -> None:
        self.session = session
        self.args = args
        self.outdir = Path(args.outdir)
        self.last = resumed  # kept beside the next one

    def __call__(self, samples: str | None = None) -> None:
        """Checkpoint now (collective); ``samples``: the sample series to store with it."""
        self.session(f"write_restart {self.outdir}/restart.tmp")
        if self.session.rank == 0:
            if samples is not None:
                write_text(self.outdir / checkpoint.SAMPLES, samples)
            self.last = checkpoint.record(self.outdir, signature(self.args),
                                          self.outdir / "restart.tmp", self.session.step,
                                          self.last)


def _verdict_attrs(verdict: SteadyState) -> dict[str, Any]:
    fields = asdict(verdict)
    return {
        "stop_reason": fields.pop("reason"),
        **{f"steady_{k}" if not k.startswith("strain") else k: v for k, v in fields.items()},
    }


def _rule(args: argparse.Namespace, strain: np.ndarray, stress: dict[str, np.ndarray],
          at_end: bool) -> SteadyState:
    """The stop rule on the sigma_xy series of ``stress`` (columns sigma_xx, sigma_yy,
    sigma_zz, sigma_xy), its error pooled with N1 and N2 as the tables pool them;
    ``at_end``: the run reached strain_max (its last sample may lie a little before it)."""
    companions = {"N1": stress["sigma_xx"] - stress["sigma_yy"],
                  "N2": stress["sigma_yy"] - stress["sigma_zz"]}
    verdict = steady_state(strain, stress["sigma_xy"], args.rule, companions=companions)
    if at_end and not verdict.stop:
        verdict = replace(verdict, stop=True, reason="strain_max")
    return verdict


def _write_h5(args: argparse.Namespace, frame: Columns, verdict: SteadyState,
              extra: dict[str, Any], units: dict[str, str] | None = None) -> None:
    attrs = {
        **json.loads(args.attrs),
        **args.planned,
        "code_hash": args.code_hash,
        **_verdict_attrs(verdict),
        **extra,
        "stop_rule": {**args.rule.attrs(), "chunk_strain": args.chunk_strain},
        "versions": software_versions(),
    }
    write_timeseries(args.h5, frame, attrs, units=units)


# --------------------------------------------------------------------------------------------
# Jobs
# --------------------------------------------------------------------------------------------


def run_shear(session: Session, args: argparse.Namespace,
              resumed: checkpoint.Checkpoint | None) -> None:
    """Constant-rate shear in chunks until the stop rule or strain_max (see in.shear).

    A fixed step runs a known number of steps per chunk; the adaptive step (integrator
    adaptive) runs until the first sample at or past the chunk's end strain (in.shear's
    ``strain_stop`` and its fix halt), its samples the steps that end on one."""
    outdir = Path(args.outdir)
    save = Checkpoints(session, args, resumed)
    session.file(args.input)
    rate = session.value("v_rate")
    dt = session.value("dt")
    variables = {name: values[0] for name, *values in args.var if values}
    adaptive = args.planned.get("integrator", variables.get("integrator")) == "adaptive"
    steps_per_chunk = max(1, math.ceil(args.chunk_strain / (rate * dt) - 1e-9))
    nmax = math.ceil(args.rule.strain_max / (rate * dt) - 1e-9)
    start, step0 = time.monotonic(), session.step
    strain_done = 0.0

    def judge() -> tuple[Columns, SteadyState]:
        nonlocal strain_done
        frame = read_lammps_arrays(outdir / checkpoint.SAMPLES, step_column="TimeStep")
        strain_done = float(frame["strain"][-1])
        verdict = _rule(args, frame["strain"], frame, at_end=finished())
        if adaptive:
            left = max(args.rule.strain_max - strain_done, 0.0) / max(strain_done, 1e-300)
            done = 1.0
        else:
            done, left = session.step - step0, nmax - session.step
        _progress(session, args, start, strain_done, frame["sigma_xy"][-1], verdict,
                  done, left)
        return frame, verdict

    def finished() -> bool:
        if adaptive:
            return strain_done >= args.rule.strain_max * (1 - 1e-9)
        return session.step >= nmax

    def run_chunk() -> None:
        if adaptive:
            # to the first sample at or past the chunk's end (in.shear's fix chunk_end)
            session.set("strain_stop", format(min(strain_done + args.chunk_strain,
                                                  args.rule.strain_max), ".17g"))
            session("run 1000000000")
        else:
            session(f"run {min(steps_per_chunk, nmax - session.step)}")

    verdict = None
    if resumed:
        # the adaptive step's v_strain is that of its last forces, none yet after read_restart
        strain = session.value("time") * rate if adaptive else session.value("v_strain")
        session.say(f"shear: resumed from the checkpoint at step {session.step}"
                    f" (strain {strain:.4f})")
        # the rule first: a run killed after its last checkpoint, while it finished, stops
        # where the uninterrupted one did instead of running one chunk more
        frame, verdict = judge()

    while verdict is None or not (verdict.stop or finished()):
        if session.step > step0:
            _reread(session, args)
        run_chunk()
        save()
        frame, verdict = judge()
    # the next rate starts from this end state, and its runtime estimate and choice of
    # integrator use forward Euler's bound in it (whatever this run's integrator): both taken
    # from the last checkpoint re-read, as a run resumed at its end takes them (read_restart
    # changes the last bit of the coordinates, which Coulomb friction amplifies), and after a
    # fresh neighbour build (write_restart rebuilds the ghosts under the old lists: the bound
    # was up to 30% off)
    if session.step > step0:
        _reread(session, args)
    session("run 0 post no")
    extra = {"dt": dt, "dt_stable_end": session.value("f_move[2]")}
    if adaptive:
        steps = frame["TimeStep"]
        extra["steps_per_strain"] = float((steps[-1] - steps[0]) / max(strain_done, 1e-300))
    _finish(session, args, f"shear: done, {session.step} steps", frame, verdict, extra)


def _reread(session: Session, args: argparse.Namespace) -> None:
    """Continue from the checkpoint just written, as a run resumed from it would: read_restart
    changes the last bit of the coordinates, so only a run that re-reads every checkpoint is
    the resumed one bit for bit."""
    restart = Path(args.outdir) / checkpoint.restart_name(session.step)
    session("clear")
    session.set("resume", "1")
    session.set("restart_file", str(restart))
    session.file(args.input)


def _finish(session: Session, args: argparse.Namespace, done: str, frame: Columns,
            verdict: SteadyState, extra: dict[str, Any],
            units: dict[str, str] | None = None) -> None:
    """End state, HDF5 series, and the checkpoint removed: a finished run leaves none."""
    outdir = Path(args.outdir)
    session(f"write_data {outdir}/final.data nocoeff")
    session.say(f"{done}, stopped by {verdict.reason}")
    if session.rank == 0:
        _write_h5(args, frame, verdict, extra, units=units)
        checkpoint.remove(outdir)


def _progress(session: Session, args: argparse.Namespace, start: float, strain: float,
              sigma: float, verdict: SteadyState, done: int, left: int) -> None:
    elapsed = time.monotonic() - start
    eta = elapsed * left / max(done, 1)
    error = (f"{verdict.sem / abs(verdict.mean):.1%}"
             if np.isfinite(verdict.sem) and verdict.mean != 0 else "n/a")
    session.say(
        f"progress: strain {strain:.3f} of at most {args.rule.strain_max:g}, sigma_xy {sigma:.4e},"
        f" steady from {verdict.strain_transient:.2f}, error {error}"
        f" (target {args.rule.precision:.1%}), n_eff {verdict.n_eff:.1f}, wall {elapsed:.1f} s,"
        f" at most {eta:.0f} s left"
    )


def run_quasistatic(session: Session, args: argparse.Namespace,
                    resumed: checkpoint.Checkpoint | None) -> None:
    """Athermal quasi-static shear: tilt steps, each relaxed, until the stop rule or
    strain_max (see in.quasistatic and relax_step.lmp)."""
    outdir = Path(args.outdir)
    save = Checkpoints(session, args, resumed)
    session.file(args.input)
    dgamma = session.value("v_dgamma")
    relax_setup = "include " + str(Path(args.input).with_name("relax_setup.lmp"))
    relax_step = "include " + str(Path(args.input).with_name("relax_step.lmp"))
    rows: list[list[float]] = []
    if resumed:
        done = session.step  # the checkpoint stores the number of steps done as its time step
        rows = np.loadtxt(outdir / checkpoint.SAMPLES, ndmin=2)[: done + 1].tolist()
        session.say(f"quasistatic: resumed from the checkpoint after {done} steps"
                    f" (strain {done * dgamma:.4f})")
    else:
        session("reset_timestep 0")
        session(relax_setup)
        session(relax_step)
        rows.append(_qs_sample(session, 0, 0.0))
        _check_relaxed(session, 0, 0.0)
    steps_per_chunk = max(1, round(args.chunk_strain / dgamma))
    nmax = math.ceil(args.rule.strain_max / dgamma - 1e-9)
    start, k0 = time.monotonic(), len(rows) - 1
    # a resumed run judges its checkpoint's samples first: killed after its last checkpoint,
    # while it finished, it stops where the uninterrupted one did
    judge_first = resumed is not None
    while True:
        k = len(rows) - 1
        if k < nmax and not judge_first:
            if k > k0:
                _reread(session, args)
            session(relax_setup)  # renewed per chunk, so that a resumed run sets up alike
            first = k + 1
            for k in range(first, min(first - 1 + steps_per_chunk, nmax) + 1):
                session("change_box all xy delta $(v_dgamma*ly) remap")
                if session.value("xy") > 0.5 * session.value("lx"):
                    # the same lattice, tilted back by one box length: nothing moves
                    session("change_box all xy final $(xy-lx)")
                session("reset_timestep 0")
                session(relax_step)
                rows.append(_qs_sample(session, k, k * dgamma))
                _check_relaxed(session, k, k * dgamma)
            session(f"reset_timestep {k}")
            save(_rows_text(rows))
        judge_first = False
        data = np.asarray(rows)
        stress = {c: data[:, QUASISTATIC_COLUMNS.index(c)]
                  for c in ("sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy")}
        verdict = _rule(args, data[:, 1], stress, at_end=k >= nmax)
        _progress(session, args, start, data[-1, 1], data[-1, 5], verdict, k - k0, nmax - k)
        if verdict.stop or k >= nmax:
            break
    if k > k0:  # the end state as a run resumed at the last checkpoint has it
        _reread(session, args)
    frame = {name: data[:, k] for k, name in enumerate(QUASISTATIC_COLUMNS)}
    frame["step"] = frame["step"].astype(np.int64)
    frame["iterations"] = frame["iterations"].astype(np.int64)
    window = frame["strain"] >= verdict.strain_transient
    drops = stress_drops(frame["sigma_xy"][window]) if window.sum() > 2 else None
    extra = {
        "dgamma": dgamma,
        "n_events": drops.count if drops else 0,
        "mean_drop": drops.mean_size if drops else float("nan"),
        "max_drop": drops.max_size if drops else float("nan"),
        "fnorm_max": float(frame["fnorm"].max()),
        "ftol": session.value("v_ftol_now"),
    }
    _finish(session, args, f"quasistatic: done, {k} steps", frame, verdict, extra,
            units=QUASISTATIC_UNITS)


#: Pushes along the unstable mode before a packing counts as one that cannot be made stable,
#: and the first push (norm of the displacement over all atoms, R), doubled at each retry.
STABILITY_PUSHES = 5
STABILITY_PUSH = 0.1


def _variables(args: argparse.Namespace) -> dict[str, str]:
    """The job's LAMMPS -var values (the first of each)."""
    return {name: values[0] for name, *values in args.var if values}


def run_compress(session: Session, args: argparse.Namespace) -> None:
    """The compression of in.compress, then a packing made mechanically stable: a force
    balance is not a minimum, and every later stage takes the packing to be one."""
    session.file(args.input)
    variables = _variables(args)
    for push in range(STABILITY_PUSHES + 1):
        constants = elastic.elastic_constants(session.lmp, rattlers=args.rattler_contacts,
                                              compute_id="stability")
        if constants.stable:
            break
        if push == STABILITY_PUSHES:
            raise JobFailed(
                f"the packing is not mechanically stable after {push} pushes along its "
                f"unstable mode: lowest Hessian eigenvalue {constants.lambda_min:.3e} E* R "
                f"(tolerance {constants.eigen_tolerance:.1e})")
        size = STABILITY_PUSH * 2**push
        session.say(f"compress: unstable packing, lowest Hessian eigenvalue "
                    f"{constants.lambda_min:.3e} E* R (tolerance "
                    f"{constants.eigen_tolerance:.1e}): pushed by {size:g} R along its mode"
                    " and relaxed again")
        for k, axis in enumerate("xyz", start=1):
            session(f"variable push_{axis} atom {size!r}*c_stability[{k}]")
        session("displace_atoms all move v_push_x v_push_y v_push_z")
        session(f"include {variables['inputs']}/relax.lmp")
        session("uncompute stability")
    session.say(f"compress: stable, lowest Hessian eigenvalue {constants.lambda_min:.3e} E* R")
    if push:
        session(f"write_data {variables['data_out']} nocoeff")


def run_statics(session: Session, args: argparse.Namespace) -> None:
    """The protocols of in.statics, then the elastic constants of its reference state."""
    session.file(args.input)
    reference = f"{_variables(args)['out']}.ref.dump"
    session(f"read_dump {reference} 0 x y z box yes replace yes format native")
    constants = elastic.elastic_constants(session.lmp, rattlers=args.rattler_contacts)
    session.say(f"statics: G_iso {constants.G_iso:.6e} E*, lowest Hessian eigenvalue "
                f"{constants.lambda_min:.3e} E* R")
    if session.rank == 0:
        write_json(args.elastic, elastic.to_record(constants))


def _check_relaxed(session: Session, k: int, strain: float) -> None:
    """Fail (JobFailed) if the relaxation of step ``k`` stopped above its force tolerance: at
    its iteration cap or a line-search failure, an unrelaxed state would enter sigma_y."""
    fnorm, ftol = session.value("fnorm"), session.value("v_ftol_now")
    if not fnorm <= ftol * (1.0 + 1e-9):
        raise JobFailed(
            f"the relaxation of quasi-static step {k} (strain {strain:.4f}) stopped at net "
            f"force {fnorm:.3e} above its tolerance {ftol:.3e} after "
            f"{session.step} iterations (cap {session.value('v_relax_iterations'):.0f}): "
            "raise quasistatic.ftol_rel or try another quasistatic.relax; the run's last "
            "checkpoint is kept"
        )


def _qs_sample(session: Session, k: int, strain: float) -> list[float]:
    values = [session.value(f"v_sigma_{c}") for c in ("xx", "yy", "zz", "xy", "xz", "yz")]
    return [k, strain, *values, session.value("pe"), session.value("v_Z"),
            session.value("fnorm"), session.step]


def _rows_text(rows: list[list[float]]) -> str:
    header = "# " + " ".join(QUASISTATIC_COLUMNS) + "\n"
    return header + "".join(" ".join(f"{v:.17g}" for v in row) + "\n" for row in rows)


def _resume_variables(args: argparse.Namespace,
                      resumed: checkpoint.Checkpoint | None) -> list[list[str]]:
    """LAMMPS variables ``resume`` (0 or 1) and ``restart_file`` (the checkpoint to read)."""
    if resumed is None:
        return [["resume", "0"], ["restart_file", "none"]]
    return [["resume", "1"], ["restart_file", str(Path(args.outdir) / resumed.restart)]]


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        if args.job in ("shear", "quasistatic"):
            args.rule = StopRule.from_args(args)  # checked before any compute is spent
        planned = make_plan(args)  # before the signature: the plan is part of it
        resumed, notes = None, []
        if args.outdir:
            outdir = Path(args.outdir)
            if (outdir / checkpoint.MANIFEST).exists():
                resumed, notes = checkpoint.usable(outdir, signature(args))
            outdir.mkdir(parents=True, exist_ok=True)
        session = Session([*args.var, *planned, *_resume_variables(args, resumed)])
        if args.planned:
            session.say(f"{args.job}: plan " + ", ".join(f"{key} {value:.6g}"
                        if isinstance(value, float) else f"{key} {value}"
                        for key, value in args.planned.items()))
        for note in notes:
            session.say(f"{args.job}: {note}")
        if notes:
            session.say(f"{args.job}: " + (f"resuming from the checkpoint at step {resumed.step}"
                                           if resumed else "starting afresh"))
        if resumed and session.rank == 0:
            checkpoint.rewind_samples(outdir / checkpoint.SAMPLES, resumed.step)
        if args.job == "shear":
            run_shear(session, args, resumed)
        elif args.job == "quasistatic":
            run_quasistatic(session, args, resumed)
        elif args.job == "compress":
            run_compress(session, args)
        else:
            run_statics(session, args)
        # rank 0 writes the outputs (HDF5, JSON) and removes the checkpoint alone: no rank may
        # leave before it is done, or the job can end with them half written (seen on 2 ranks:
        # a stress.h5 left as its temporary file, the checkpoint kept, exit status 0)
        session.barrier()
    except Exception as error:  # noqa: BLE001 - every failure becomes the one-line message
        reason = " ".join(str(error).split()) or type(error).__name__
        message = f"{args.describe} failed: {reason}"
        print(message, flush=True)
        # a failure on one rank only would leave the others waiting in a collective call
        os._exit(1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
