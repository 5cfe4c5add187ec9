"""Step of the run summary that ``snakemake --report`` shows: how long each stage took.

Every rule writes a Snakemake benchmark (``results/benchmarks/<rule>/<job>.tsv``: wall time,
CPU time, peak memory) except the rules cached between runs, which Snakemake does not let
declare one; those are timed from the ``finished in`` line that :func:`motorloop.steps.run_step`
writes at the end of every log: wall time, CPU time and peak memory (logs of older versions give
the wall time only).
"""

from __future__ import annotations

import logging
import os
import re
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["summarise_benchmarks"]  # the steps, one per rule

log = logging.getLogger("motorloop")

# run_step's last log line: "<rule> finished in <s> s, CPU <s> s, peak RSS <MB> MB"; before
# CPU time and memory were logged it ended after the wall time, and such logs stay readable
FINISHED = re.compile(r"\b(?P<rule>\w+) finished in (?P<seconds>[0-9.]+) s"
                      r"(?:, CPU (?P<cpu_s>[0-9.]+) s, peak RSS (?P<max_rss_mb>[0-9.]+) MB)?$",
                      re.MULTILINE)
JOB_COLUMNS = ["stage", "rule", "job", "wall_s", "cpu_s", "max_rss_mb", "timed_by"]
# the report's front page sets its text in a column of at most 32 rem beside the rule graph,
# narrower in a smaller window; the whole stage table is wider (a job name cannot wrap) and ran
# under the graph, so the front page shows these columns, named for readers and written in
# words that wrap, and the rest stays in stage_times.csv
FRONT_PAGE_COLUMNS = {"stage": "stage", "jobs": "jobs", "wall_s": "wall time",
                      "cpu_s": "CPU time", "max_rss_mb": "peak memory"}


def read_benchmark(path: str | os.PathLike) -> dict:
    """Wall time (s), CPU time (s) and peak resident memory (MB) of one Snakemake benchmark.

    Snakemake writes ``NA`` where it could not measure (a job shorter than its sampling
    interval); those become NaN.
    """
    table = pd.read_csv(path, sep="\t", na_values=["NA", "-"])
    missing = {"s", "cpu_time", "max_rss"} - set(table.columns)
    if missing:
        raise ValueError(f"{path}: not a Snakemake benchmark (no column {min(missing)!r})")
    # one row per repeat (benchmark repeats); the summary counts the job once, by its mean
    return {"wall_s": float(table["s"].mean()), "cpu_s": float(table["cpu_time"].mean()),
            "max_rss_mb": float(table["max_rss"].max())}


def logged_times(path: str | os.PathLike, rule: str) -> dict | None:
    """Wall time (s), CPU time (s) and peak resident memory (MB) of the step, from the last
    ``finished in`` line of its log; None if it has none (the job failed or is running).

    A log written before run_step logged CPU time and memory gives NaN for those two.
    """
    matches = [m for m in FINISHED.finditer(Path(path).read_text(errors="replace"))
               if m["rule"] == rule]
    if not matches:
        return None
    last = matches[-1]
    return {"wall_s": float(last["seconds"]), "cpu_s": float(last["cpu_s"] or "nan"),
            "max_rss_mb": float(last["max_rss_mb"] or "nan")}


def job_times(benchmarks: str | os.PathLike, logs: str | os.PathLike, stages: dict[str, str],
              timed_by_log) -> tuple[pd.DataFrame, dict[str, int]]:
    """One row per job: its stage, rule, job name (the benchmark or log file's stem) and times.

    Parameters
    ----------
    benchmarks, logs
        The folders ``<rule>/<job>.tsv`` and ``<rule>/<job>.log``.
    stages
        Stage of every rule of the workflow, in the order of the stages.
    timed_by_log
        Rules that have no benchmark; their jobs are timed from their logs.

    Returns
    -------
    jobs, skipped
        The table, and the number of files left out per reason (a rule the workflow no longer
        has, a log without a ``finished`` line).
    """
    rows, skipped = [], {"rule not in the workflow": 0, "log without a finished line": 0}
    for path in sorted(Path(benchmarks).glob("*/*.tsv")):
        rule = path.parent.name
        if rule not in stages:
            skipped["rule not in the workflow"] += 1
            continue
        rows.append({"stage": stages[rule], "rule": rule, "job": path.stem,
                     **read_benchmark(path), "timed_by": "benchmark"})
    for rule in timed_by_log:
        for path in sorted((Path(logs) / rule).glob("*.log")):
            times = logged_times(path, rule)
            if times is None:
                skipped["log without a finished line"] += 1
                continue
            rows.append({"stage": stages[rule], "rule": rule, "job": path.stem, **times,
                         "timed_by": "log"})
    jobs = pd.DataFrame(rows, columns=JOB_COLUMNS)
    order = {stage: i for i, stage in enumerate(dict.fromkeys(stages.values()))}
    jobs = (jobs.assign(order=jobs["stage"].map(order)).sort_values(["order", "rule", "job"])
            .drop(columns="order").reset_index(drop=True))
    return jobs, skipped


def stage_times(jobs: pd.DataFrame) -> pd.DataFrame:
    """Per stage (in the order of ``jobs``): jobs, summed wall and CPU time, peak memory and
    the longest job; a last row ``all stages`` sums them.

    Wall times are summed over jobs (job-seconds): jobs that ran in parallel count each.
    """
    def summary(group: pd.DataFrame) -> dict:
        longest = group.loc[group["wall_s"].idxmax()]
        return {"jobs": len(group), "wall_s": group["wall_s"].sum(),
                "cpu_s": group["cpu_s"].sum(min_count=1),
                "max_rss_mb": group["max_rss_mb"].max(),
                "longest_job": f"{longest['rule']}/{longest['job']}",
                "longest_s": longest["wall_s"],
                "timed_by_log": int((group["timed_by"] == "log").sum())}

    rows = [{"stage": stage, **summary(group)}
            for stage, group in jobs.groupby("stage", sort=False)]
    if len(jobs):
        rows.append({"stage": "all stages", **summary(jobs)})
    return pd.DataFrame(rows, columns=["stage", "jobs", "wall_s", "cpu_s", "max_rss_mb",
                                       "longest_job", "longest_s", "timed_by_log"])


def duration(seconds: float) -> str:
    """Seconds as a reader counts them: ``42.5 s``, ``14 min 5 s``, ``3 h 25 min``; an empty
    string for NaN (not measured)."""
    if np.isnan(seconds):
        return ""
    if round(seconds, 1) < 60:
        return f"{seconds:.1f} s"
    minutes, rest = divmod(round(seconds), 60)
    if minutes < 60:
        return f"{minutes} min {rest} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes} min"


def memory(mb: float) -> str:
    """Megabytes as ``812 MB`` or, from 1024 MB on, ``1.5 GB``; an empty string for NaN."""
    if np.isnan(mb):
        return ""
    return f"{mb:.0f} MB" if round(mb) < 1024 else f"{mb / 1024:.1f} GB"


def front_page_table(stages: pd.DataFrame) -> pd.DataFrame:
    """The columns of :func:`stage_times` that the report's front page shows, with readable
    headers and values."""
    front = stages[list(FRONT_PAGE_COLUMNS)].assign(
        wall_s=stages["wall_s"].map(duration), cpu_s=stages["cpu_s"].map(duration),
        max_rss_mb=stages["max_rss_mb"].map(memory))
    return front.rename(columns=FRONT_PAGE_COLUMNS)


def _write_csv(table: pd.DataFrame, path) -> None:
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    table.to_csv(tmp, index=False, float_format="%.2f")
    os.replace(tmp, path)


def summarise_benchmarks(inputs, outputs, params):
    """The time of every job of the run and its sum per stage, as two CSV tables, and the
    front page's part of the stage table."""
    jobs, skipped = job_times(params["benchmarks"], params["logs"], params["stages"],
                              params["timed_by_log"])
    for reason, count in skipped.items():
        if count:
            log.info("left out %d file(s): %s", count, reason)
    stages = stage_times(jobs)
    _write_csv(stages, outputs.stages)
    _write_csv(front_page_table(stages), outputs.front)
    _write_csv(jobs, outputs.jobs)
    log.info("stage times:\n%s", stages.to_string(index=False))
