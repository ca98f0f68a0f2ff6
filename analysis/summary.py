"""What a campaign run ends with: the summary of its results, or where its logs are.

The Snakefile's ``onsuccess:`` calls :func:`on_success`, which prints :func:`campaign_summary`
and writes it to ``logs/<campaign>/summary.txt``:

- the tables and figures written (paths), and those of the campaign not made (a run that
  asked for part of the campaign);
- the runs stopped at ``strain_max`` rather than by the precision of their stop rule
  (``stop_reason`` of ``flow.csv`` and ``quasistatic.csv``): their steady means are less
  precise than asked for;
- the ordered (layered) shear runs (``ordered`` of ``flow.csv``), which the fits leave out;
- the fits with a parameter at a bound of its model (``reason`` "at bound: ...") or with a
  95% interval through zero (``<p>_lo`` <= 0 <= ``<p>_hi``), and the fits not made (another
  ``reason``), of ``fits_statics.csv``, ``fits_hb.csv`` and ``fits_master.csv``.

Each part is made from what exists: a missing table is named as such, a table without a
column the part needs says so, and nothing here raises into the workflow. ``onerror:`` calls
:func:`on_error`, which says where the logs are. ``python -m analysis.summary`` prints the
summary of a campaign at any time.

Only the standard library is imported (:mod:`csv`): the Snakefile imports this module at
every start.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

#: The tables read, by the part that reads them.
RUN_TABLES: tuple[str, ...] = ("flow", "quasistatic")
FIT_TABLES: tuple[str, ...] = ("fits_statics", "fits_hb", "fits_master")
#: Parameters of the fits of each table (columns ``p``, ``p_lo``, ``p_hi``).
FIT_PARAMS: Mapping[str, tuple[str, ...]] = {
    "fits_statics": ("phi_c", "exponent", "prefactor", "Z_c"),
    "fits_hb": ("yield", "k", "m"),
    "fits_master": ("yield", "k", "m"),
}
#: Start of the ``reason`` of a fit with a parameter at a bound (analysis.tables.AT_BOUND;
#: not imported, to keep pandas out of the Snakefile's start).
AT_BOUND = "at bound"

Row = Mapping[str, str]


def read_rows(path: str | os.PathLike[str]) -> list[dict[str, str]] | None:
    """The rows of a CSV table as dicts of strings; None if it is missing or unreadable."""
    try:
        with open(path, newline="") as handle:
            return list(csv.DictReader(handle))
    except (OSError, csv.Error, UnicodeDecodeError):
        return None


def _number(text: str | None) -> float:
    """A table's number; NaN for a missing or non-numeric value."""
    try:
        return float(text) if text not in (None, "") else math.nan
    except ValueError:
        return math.nan


def _g(text: str | None, digits: int = 3) -> str:
    value = _number(text)
    return f"{value:.{digits}g}" if math.isfinite(value) else str(text)


def _nearfield(row: Row) -> str:
    """'none', 'ehd' or 'mu=0.1'."""
    nearfield = row.get("nearfield", "?")
    return f"mu={_g(row.get('mu'))}" if nearfield == "mu" else nearfield


def flow_label(row: Row) -> str:
    """'power1.5 none phi=0.7 rate_G=0.0001 seed=1' for a row of flow.csv."""
    rate = (f"rate_G={_g(row['rate_G'])}" if math.isfinite(_number(row.get("rate_G")))
            else f"rate_Estar={_g(row.get('rate_Estar'))}")
    return (f"{row.get('law', '?')} {_nearfield(row)} phi={_g(row.get('phi'))} {rate}"
            f" seed={row.get('seed', '?')}")


def quasistatic_label(row: Row) -> str:
    """'power5 phi=0.7 seed=2' for a row of quasistatic.csv."""
    return f"{row.get('law', '?')} phi={_g(row.get('phi'))} seed={row.get('seed', '?')}"


def fit_label(table: str, row: Row) -> str:
    """The fit of a row of fits_statics.csv ('power3 G_free'), fits_hb.csv ('power3 none
    phi=0.8 sigma free') or fits_master.csv ('power3 none vs G N1 quasistatic')."""
    if table == "fits_statics":
        return f"{row.get('law', '?')} {row.get('quantity', '?')}"
    curve = f"{row.get('law', '?')} {_nearfield(row)}"
    where = (f"phi={_g(row.get('phi'))}" if table == "fits_hb"
             else f"vs {row.get('scaling', '?')}")
    return f"{curve} {where} {row.get('quantity', '?')} {row.get('yield_source', '?')}"


def strain_max_runs(rows: Iterable[Row], label: Callable[[Row], str]) -> list[str]:
    """The runs of a table that stopped at strain_max (``stop_reason``), labelled."""
    return [label(row) for row in rows if row.get("stop_reason") == "strain_max"]


def ordered_runs(rows: Iterable[Row]) -> list[str]:
    """The shear runs of flow.csv flagged ``ordered``, labelled, with their layering score."""
    out = []
    for row in rows:
        if str(row.get("ordered", "")).strip().lower() in ("true", "1"):
            score = f" (layering {_g(row['layering'])})" if "layering" in row else ""
            out.append(flow_label(row) + score)
    return out


def zero_intervals(row: Row, params: Sequence[str]) -> list[str]:
    """'yield in [-0.0002, 0.0003]' for each parameter whose 95% interval contains zero."""
    out = []
    for name in params:
        low, high = _number(row.get(f"{name}_lo")), _number(row.get(f"{name}_hi"))
        if math.isfinite(low) and math.isfinite(high) and low <= 0.0 <= high:
            out.append(f"{name} in [{low:.3g}, {high:.3g}]")
    return out


def flagged_fits(table: str, rows: Iterable[Row]) -> tuple[list[str], list[str]]:
    """The fits of a fit table at a bound or with an interval through zero, and the fits not
    made, labelled with what is wrong.

    Returns
    -------
    (list of str, list of str)
        ``"<fit>: at bound: yield = 0 (lower); k in [-1, 3]"`` lines, and ``"<fit>: <why>"``
        lines of the fits not made.
    """
    params = FIT_PARAMS[table]
    flagged, unmade = [], []
    for row in rows:
        reason = (row.get("reason") or "").strip()
        if reason and not reason.startswith(AT_BOUND):
            unmade.append(f"{fit_label(table, row)}: {reason}")
            continue
        notes = ([reason] if reason else []) + zero_intervals(row, params)
        if notes:
            flagged.append(f"{fit_label(table, row)}: {'; '.join(notes)}")
    return flagged, unmade


def _missing_column(rows: list[dict[str, str]], column: str) -> bool:
    return bool(rows) and column not in rows[0]


def _section(title: str, lines: Sequence[str], indent: str = "    ") -> list[str]:
    return [title, *(indent + line for line in lines)]


def campaign_summary(results: str | os.PathLike[str], expected: Sequence[str] = (),
                     now: float | None = None) -> str:
    """The summary of the campaign whose results are in ``results`` (module docstring).

    Parameters
    ----------
    results
        The campaign's results folder (``results/<campaign>``, with ``tables/``).
    expected
        The tables and figures of the whole campaign (paths); those that exist are listed as
        written, the others as not made. Empty: whatever ``tables/`` and ``figures/`` hold.
    now
        The time stamped in the header (seconds since the epoch); now by default.

    Returns
    -------
    str
        The summary, several lines, ending in a newline.
    """
    results = Path(results)
    tables = results / "tables"
    if not expected:
        expected = sorted(str(p) for folder in ("tables", "figures")
                          for p in (results / folder).glob("*") if p.is_file())
    written = [p for p in expected if os.path.exists(p)]
    missing = [p for p in expected if not os.path.exists(p)]
    stamp = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(now))
    out = [f"Campaign {results.name}: summary of {results} ({stamp})", ""]
    out += _section(f"Tables and figures written ({len(written)}):", written or ["none"])
    if missing:
        out += _section(f"Not made (not asked for, or failed) ({len(missing)}):", missing)
    rows = {name: read_rows(tables / f"{name}.csv") for name in (*RUN_TABLES, *FIT_TABLES)}

    out.append("")
    out.append("Runs stopped at strain_max rather than by precision:")
    labels = {"flow": ("shear runs", flow_label), "quasistatic": (
        "quasi-static runs", quasistatic_label)}
    for name in RUN_TABLES:
        what, label = labels[name]
        table = rows[name]
        if table is None:
            out.append(f"  {name}.csv: not written")
        elif _missing_column(table, "stop_reason"):
            out.append(f"  {name}.csv: no stop_reason column")
        else:
            runs = strain_max_runs(table, label)
            out += _section(f"  {what} ({name}.csv): {len(runs)} of {len(table)}", runs,
                            indent="      ")

    out.append("")
    flow = rows["flow"]
    if flow is None:
        out.append("Ordered runs (kept out of the fits): flow.csv not written")
    elif _missing_column(flow, "ordered"):
        out.append("Ordered runs (kept out of the fits): flow.csv has no ordered column")
    else:
        runs = ordered_runs(flow)
        out += _section(f"Ordered runs (kept out of the fits): {len(runs)} of {len(flow)}",
                        runs)

    out.append("")
    out.append("Fits at a bound or with a 95% interval through zero:")
    not_made: list[str] = []
    for name in FIT_TABLES:
        table = rows[name]
        if table is None:
            out.append(f"  {name}.csv: not written")
            continue
        flagged, unmade = flagged_fits(name, table)
        out += _section(f"  {name}.csv: {len(flagged)} of {len(table)}", flagged,
                        indent="      ")
        if unmade:
            not_made += _section(f"  {name}.csv: {len(unmade)} of {len(table)}", unmade,
                                 indent="      ")
    out.append("")
    out += ["Fits not made:", *not_made] if not_made else ["Fits not made: none"]
    return "\n".join(out).rstrip("\n") + "\n"


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _refresh_progress(logs: Path, note: str | None = None) -> None:
    """Bring the progress line up to date, if the run has one, with ``note`` at its end."""
    from analysis import progress

    line = progress.update(logs / "progress.txt", note=note)
    if line is not None:
        print(f"progress ({logs / 'progress.txt'}): {line}")


def on_success(results: str | os.PathLike[str], logs: str | os.PathLike[str],
               expected: Sequence[str] = ()) -> str:
    """onsuccess: print the campaign's summary, write it to ``<logs>/summary.txt`` and bring
    the progress line up to date. Never raises: a summary is not worth a failed run.

    Returns
    -------
    str
        The summary ("" if it could not be made).
    """
    logs = Path(logs)
    try:
        _refresh_progress(logs)
        text = campaign_summary(results, expected)
        _atomic_write(logs / "summary.txt", text)
        print(f"\n{text}(also in {logs / 'summary.txt'})")
        return text
    except Exception as error:  # see the docstring
        print(f"summary: not made ({type(error).__name__}: {error})", file=sys.stderr)
        return ""


def on_error(logs: str | os.PathLike[str],
             snakemake_log: str | Sequence[str] | None = None) -> str:
    """onerror: say where the logs are (and bring the progress line up to date).

    Parameters
    ----------
    logs
        The campaign's logs folder (``logs/<campaign>``).
    snakemake_log
        Snakemake's own log file(s), the ``log`` of the handler.

    Returns
    -------
    str
        The message printed.
    """
    logs = Path(logs)
    try:
        _refresh_progress(logs, note=f"the run stopped with failed jobs (logs in {logs}/)")
    except Exception as error:  # the message below matters more
        print(f"progress: not updated ({error})", file=sys.stderr)
    lines = [
        "The campaign stopped with failed jobs (each named above with its reason, by the"
        " launcher or Snakemake).",
        f"  job logs: {logs}/ (one per job, beside its results path: LAMMPS, the stop rule's"
        " progress, Python)",
        f"  progress: {logs / 'progress.txt'}",
    ]
    if snakemake_log:
        files = [snakemake_log] if isinstance(snakemake_log, str) else list(snakemake_log)
        lines.append(f"  Snakemake's log: {', '.join(str(f) for f in files)}")
    lines.append("  Run the same command again to retry: finished jobs are kept, killed shear"
                 " and quasi-static runs resume from their checkpoints.")
    message = "\n".join(lines)
    print(message, file=sys.stderr)
    return message


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m analysis.summary [--campaign NAME]``: print a campaign's summary."""
    parser = argparse.ArgumentParser(prog="python -m analysis.summary",
                                     description="Print the summary of a campaign's results.")
    parser.add_argument("--campaign", default="default", help="its name (results/<NAME>)")
    args = parser.parse_args(argv)
    print(campaign_summary(Path("results") / args.campaign), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
