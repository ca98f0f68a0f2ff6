"""The one logging set-up of the workflow's Python scripts: each writes its rule's ``log:``.

Every script under ``workflow/scripts/`` starts with ``log = configure_logging(snakemake)``: the
messages of the script and of the ``analysis`` package (level INFO), Python's warnings and an
uncaught exception with its traceback go to the rule's log file, so a failed job's log says why.
"""

from __future__ import annotations

import logging
import sys
import traceback
from typing import Any


def configure_logging(snakemake: Any) -> logging.Logger:
    """Send logging, warnings and uncaught exceptions to ``snakemake.log[0]``.

    Parameters
    ----------
    snakemake
        The object Snakemake gives a ``script:`` (its ``log``, ``rule`` and ``wildcards``).

    Returns
    -------
    logging.Logger
        The logger of the rule, named after it.
    """
    logging.basicConfig(
        filename=snakemake.log[0], level=logging.INFO, force=True,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    logging.captureWarnings(True)
    log = logging.getLogger(snakemake.rule)

    def log_uncaught(kind: type[BaseException], error: BaseException, tb: Any) -> None:
        log.error("failed: %s", "".join(traceback.format_exception(kind, error, tb)).strip())
        sys.__excepthook__(kind, error, tb)

    sys.excepthook = log_uncaught
    wildcards = ", ".join(f"{k}={v}" for k, v in snakemake.wildcards.items())
    log.info("rule %s%s", snakemake.rule, f" ({wildcards})" if wildcards else "")
    return log
