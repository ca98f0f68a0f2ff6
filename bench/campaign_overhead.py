"""Share of a finished campaign's wall time spent outside LAMMPS.

Usage, from a checkout with the environment set up, on a campaign not yet run there::

    python bench/campaign_overhead.py --campaign default --cores 2 -- \
        --configfile config/config.yaml

runs ``snakemake --cores <cores> <the arguments after -->`` and times it (``--wall S``
instead reports on a campaign already run, in S seconds of wall time). Inside LAMMPS is the
sum of the "Loop time" lines of every LAMMPS log under ``logs/<campaign>`` (the rules' logs
hold LAMMPS's screen output): the time LAMMPS spends in
runs and minimisations, without its start-up, input parsing and file writing, so the share
outside LAMMPS is an upper bound. With ``--cores`` > 1 the jobs overlap, so the LAMMPS time
is compared with cores x wall; the per-rule sums of the Snakemake benchmark files
(``benchmarks/<campaign>/<rule>/...tsv``, wall seconds per job) are printed alongside.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from collections import defaultdict
from datetime import datetime
from pathlib import Path

STAMP = re.compile(r"^\[(\w{3} \w{3} +\d+ \d\d:\d\d:\d\d \d{4})\]")
LOOP = re.compile(r"^Loop time of ([\d.eE+-]+) on (\d+) procs?", re.MULTILINE)


def lammps_seconds(logs: Path) -> dict[str, float]:
    """Per rule (first folder under ``logs``): summed LAMMPS loop time x ranks, seconds."""
    out: dict[str, float] = defaultdict(float)
    for path in logs.rglob("*.log"):
        for loop, procs in LOOP.findall(path.read_text(errors="replace")):
            out[path.relative_to(logs).parts[0]] += float(loop) * int(procs)
    return dict(out)


def job_seconds(snakemake_logs: list[Path]) -> dict[str, float]:
    """Per rule: summed durations of its jobs (1 s resolution) from Snakemake's own logs."""
    out: dict[str, float] = defaultdict(float)
    for path in snakemake_logs:
        start: dict[str, datetime] = {}
        stamp = None
        for line in path.read_text().splitlines():
            m = STAMP.match(line)
            if m:
                stamp = datetime.strptime(m.group(1), "%a %b %d %H:%M:%S %Y")
                continue
            m = re.match(r"^\s+jobid: (\d+)", line)
            if m and stamp and m.group(1) not in start:
                start[m.group(1)] = stamp
            m = re.match(r"^Finished jobid: (\d+) \(Rule: (\w+)\)", line)
            if m and m.group(1) in start and stamp:
                out[m.group(2)] += (stamp - start.pop(m.group(1))).total_seconds()
    return dict(out)


def benchmark_seconds(benchmarks: Path) -> dict[str, float]:
    """Per rule: summed wall seconds of the Snakemake benchmark files."""
    out: dict[str, float] = defaultdict(float)
    for path in benchmarks.rglob("*.tsv"):
        lines = path.read_text().splitlines()
        if len(lines) > 1:
            out[path.relative_to(benchmarks).parts[0]] += float(lines[1].split("\t")[0])
    return dict(out)


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaign", required=True)
    parser.add_argument("--cores", type=int, default=2)
    parser.add_argument("--wall", type=float, help="wall seconds of a campaign already run")
    parser.add_argument("--snakemake-logs", type=Path, nargs="*", default=[],
                        help="with --wall: Snakemake's logs of that campaign (.snakemake/log)")
    parser.add_argument("snakemake_args", nargs="*")
    args = parser.parse_args()
    if args.wall is None:
        t0 = time.time()
        cmd = [str(Path(sys.executable).parent / "snakemake"), "--cores", str(args.cores),
               *args.snakemake_args]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.time() - t0
        logs = [p for p in Path(".snakemake/log").glob("*.log") if p.stat().st_mtime >= t0]
    else:
        wall = args.wall
        logs = args.snakemake_logs
    jobs = job_seconds(logs)
    lmp = lammps_seconds(Path("logs") / args.campaign)
    if not lmp:
        sys.exit(f"no LAMMPS loop times in the logs under {Path('logs') / args.campaign}: with "
                 "--wall, run the campaign first, from the repository (e.g. .venv/bin/snakemake "
                 "--cores 2 --configfile config/config.yaml), or leave --wall out to run it here")
    bench = benchmark_seconds(Path("benchmarks") / args.campaign)
    print("LAMMPS loops by stage (log folder), benchmark files by stage, jobs by rule:")
    print(f"{'stage':<12}{'benchmarked s':>14}{'LAMMPS loop s':>15}")
    for rule in sorted(set(lmp) | set(bench)):
        print(f"{rule:<12}{bench.get(rule, 0.0):>14.1f}{lmp.get(rule, 0.0):>15.1f}")
    print(f"{'rule':<20}{'job s':>8}")
    for rule in sorted(jobs):
        print(f"{rule:<20}{jobs[rule]:>8.0f}")
    total_all = sum(jobs.values())
    total_lmp = sum(lmp.values())
    total_jobs = sum(bench.values())
    print(f"Snakemake wall {wall:.0f} s on {args.cores} cores = {args.cores * wall:.0f} core-s; "
          f"benchmarked jobs {total_jobs:.0f} s; LAMMPS loops {total_lmp:.0f} core-s")
    print(f"outside LAMMPS: {1.0 - total_lmp / (args.cores * wall):.1%} of the core-seconds "
          f"(upper bound); benchmarked jobs outside their LAMMPS loops: "
          f"{1.0 - total_lmp / total_jobs:.1%}" if total_jobs else "")
    if total_all:
        share = 1.0 - total_lmp / total_all
        print(f"all jobs {total_all:.0f} s, outside LAMMPS loops: {share:.1%}")


if __name__ == "__main__":
    main()
