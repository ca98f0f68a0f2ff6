"""A single-node SLURM cluster on localhost for the tests: munged, slurmctld and slurmd.

The tests start and stop the daemons themselves (these machines have no systemd). All
their files (munge key and socket, slurm.conf, state, spool, logs) live in one temporary
folder. One file lies outside it: /etc/slurm/slurm.conf is a symbolic link to that
slurm.conf while the cluster runs, because the SLURM commands inside a job (the `srun`
of the Snakemake job step) look for their configuration only there: the executor's job
step removes SLURM_CONF from their environment.

No accounting (no slurmdbd and database): the executor reads job states from `squeue`,
which lists finished jobs for MinJobAge seconds. That stands up in about a second, and
the profile's `slurm-status-command: squeue` is what makes it work (the default `sacct`
never sees a job finish without accounting, and Snakemake would wait forever).
"""

from __future__ import annotations

import fcntl
import getpass
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SYSTEM_CONF = Path("/etc/slurm/slurm.conf")
TMP_PREFIX = "spg-slurm-"
# one test cluster at a time on a machine (/etc/slurm/slurm.conf is one file): a second
# test session waits for the first; the lock goes with the process that holds it
LOCK = Path("/tmp/spg-slurm.lock")


def install() -> None:
    """Install slurm-wlm and munge with apt-get if they are missing."""
    subprocess.run(["bash", str(HERE / "install_slurm.sh")], check=True)


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _node_line() -> str:
    """This machine as a SLURM node (`slurmd -C`: name, CPUs, sockets, cores, memory)."""
    out = subprocess.run(["slurmd", "-C"], capture_output=True, text=True, check=True).stdout
    line = next(line for line in out.splitlines() if line.startswith("NodeName="))
    return line


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (exited, not reaped) counts as gone
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def _read_pid(path: Path) -> int | None:
    try:
        return int(path.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


class SlurmCluster:
    """One node, one partition `debug`, jobs share the node core by core."""

    def __init__(self) -> None:
        self.root = Path(tempfile.mkdtemp(prefix=TMP_PREFIX, dir="/tmp"))
        self.root.chmod(0o755)  # munged wants its socket folder open to all
        self.run_dir = self.root / "run"
        self.conf = self.root / "slurm.conf"
        self.socket = self.run_dir / "munge.socket"
        self.node = ""
        self.env: dict[str, str] = {}
        self._pidfiles = {
            name: self.run_dir / f"{name}.pid" for name in ("munged", "slurmctld", "slurmd")
        }
        self._linked = False
        self._lock = None

    # ---- set-up

    def start(self, timeout: float = 60.0) -> SlurmCluster:
        try:
            self._start(timeout)
        except BaseException:
            self.stop()
            raise
        return self

    def _start(self, timeout: float) -> None:
        self._lock = open(LOCK, "w")
        fcntl.flock(self._lock, fcntl.LOCK_EX)
        for name in ("run", "state", "spool", "log"):
            (self.root / name).mkdir(mode=0o755)
        key_dir = self.root / "key"
        key_dir.mkdir(mode=0o700)
        key = key_dir / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        subprocess.run(
            [
                "munged",
                f"--key-file={key}",
                f"--socket={self.socket}",
                f"--pid-file={self._pidfiles['munged']}",
                f"--log-file={self.root / 'log' / 'munged.log'}",
                f"--seed-file={key_dir / 'munged.seed'}",
            ],
            check=True,
        )
        node_line = _node_line()
        self.node = node_line.split()[0].removeprefix("NodeName=")
        self.conf.write_text(self._slurm_conf(node_line))
        self._link_system_conf()
        self.env = {**os.environ, "SLURM_CONF": str(self.conf)}
        subprocess.run(["slurmctld", "-f", str(self.conf)], check=True, env=self.env)
        subprocess.run(
            ["slurmd", "-f", str(self.conf), "-N", self.node], check=True, env=self.env
        )
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            state = self.command("sinfo", "-h", "-N", "-o", "%T", check=False).stdout.strip()
            if state == "idle":
                return
            time.sleep(0.2)
        raise RuntimeError(f"the SLURM node did not come up: {self.logs()}")

    def _slurm_conf(self, node_line: str) -> str:
        log, run = self.root / "log", self.run_dir
        user = getpass.getuser()
        return "\n".join(
            [
                "# single-node test cluster of tests/cluster (slurm_cluster.py)",
                "ClusterName=spgtest",
                f"SlurmctldHost={self.node}(127.0.0.1)",
                f"SlurmUser={user}",
                f"SlurmdUser={user}",
                "AuthType=auth/munge",
                "CredType=cred/munge",
                f"AuthInfo=socket={self.socket}",
                f"SlurmctldPort={_free_port()}",
                f"SlurmdPort={_free_port()}",
                f"StateSaveLocation={self.root / 'state'}",
                f"SlurmdSpoolDir={self.root / 'spool'}",
                f"SlurmctldPidFile={run / 'slurmctld.pid'}",
                f"SlurmdPidFile={run / 'slurmd.pid'}",
                f"SlurmctldLogFile={log / 'slurmctld.log'}",
                f"SlurmdLogFile={log / 'slurmd.log'}",
                "ProctrackType=proctrack/linuxproc",
                "TaskPlugin=task/none",
                "JobAcctGatherType=jobacct_gather/none",
                "AccountingStorageType=accounting_storage/none",
                "SchedulerType=sched/backfill",
                "SelectType=select/cons_tres",
                "SelectTypeParameters=CR_Core",
                "MpiDefault=none",
                "ReturnToService=2",
                # squeue must still list a finished job when the executor next looks
                "MinJobAge=600",
                "KillWait=5",
                "InactiveLimit=0",
                f"{node_line} NodeAddr=127.0.0.1 State=UNKNOWN",
                "PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP",
                "",
            ]
        )

    def _link_system_conf(self) -> None:
        if SYSTEM_CONF.is_symlink() and TMP_PREFIX in os.readlink(SYSTEM_CONF):
            # left behind by a test session that was killed (we hold the lock): stop
            # the daemons it started, as recorded in their pid files
            stale = Path(os.readlink(SYSTEM_CONF)).parent
            for name in ("slurmctld", "slurmd", "munged"):
                pid = _read_pid(stale / "run" / f"{name}.pid")
                if pid is not None and _alive(pid):
                    _signal(pid, signal.SIGKILL)
            SYSTEM_CONF.unlink()
            shutil.rmtree(stale, ignore_errors=True)
        if SYSTEM_CONF.exists() or SYSTEM_CONF.is_symlink():
            raise RuntimeError(
                f"{SYSTEM_CONF} exists: this machine has a SLURM configuration of its own, "
                "which the test cluster will not replace"
            )
        SYSTEM_CONF.parent.mkdir(parents=True, exist_ok=True)
        SYSTEM_CONF.symlink_to(self.conf)
        self._linked = True

    # ---- use

    def command(self, *args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
        """Run a SLURM client command against this cluster."""
        return subprocess.run(
            list(args), capture_output=True, text=True, env=self.env or None, check=check,
            timeout=60,
        )

    def jobs(self) -> dict[str, tuple[str, str]]:
        """Every job squeue still knows: job id -> (state, job name)."""
        out = self.command("squeue", "--states=all", "-h", "-o", "%i|%T|%j").stdout
        rows = (line.split("|") for line in out.splitlines() if line.strip())
        return {row[0]: (row[1], row[2]) for row in rows}

    def show_job(self, jobid: str) -> dict[str, str]:
        """``scontrol show job``: its fields (JobState, Reason, TimeLimit, ...) by name."""
        out = self.command("scontrol", "show", "job", "-o", jobid).stdout
        return dict(word.split("=", 1) for word in out.split() if "=" in word)

    def logs(self) -> str:
        parts = []
        for path in sorted((self.root / "log").glob("*.log")):
            parts.append(f"--- {path.name}\n" + "\n".join(path.read_text().splitlines()[-20:]))
        return "\n".join(parts)

    # ---- tear-down

    def stop(self) -> None:
        """Cancel every job, stop the daemons this cluster started, remove its files."""
        if self.env:
            self.command("scancel", "--user", getpass.getuser(), check=False)
            self.command("scontrol", "shutdown", check=False)
        for name in ("slurmctld", "slurmd", "munged"):
            pid = _read_pid(self._pidfiles[name])
            if pid is None:
                continue
            if name == "munged":
                _signal(pid, signal.SIGTERM)
            deadline = time.monotonic() + 15
            while _alive(pid) and time.monotonic() < deadline:
                time.sleep(0.1)
            if _alive(pid):
                _signal(pid, signal.SIGKILL)
        if self._linked and SYSTEM_CONF.is_symlink():
            SYSTEM_CONF.unlink()
            self._linked = False
        shutil.rmtree(self.root, ignore_errors=True)
        if self._lock is not None:
            self._lock.close()
            self._lock = None


def _signal(pid: int, sig: signal.Signals) -> None:
    try:
        os.kill(pid, sig)
    except ProcessLookupError:
        pass
