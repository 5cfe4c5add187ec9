"""What each Snakemake rule does: read its inputs, call one science function, write its outputs.

Every rule runs ``workflow/scripts/run_step.py``, which calls :func:`run_step` with Snakemake's
``snakemake`` object. :func:`run_step` sends the log to the rule's log file, looks the step up by
rule name in :data:`STEPS` and turns a bad input into one line on stderr and a non-zero exit, so
the user reads what to fix and Snakemake removes any output. Steps live in one module per stage,
which lists them in its ``__all__`` (its other public functions are helpers, not steps).
"""

from __future__ import annotations

import logging
import os
import resource
import sys
import time
from types import ModuleType

from threadpoolctl import threadpool_limits

from motorloop.errors import InputError
from motorloop.steps import (cross_paradigm, data, dtdm, dtdm_robot, musim, musim_ablation,
                             musim_dynamics, musim_openloop, musim_reaching, musim_variants,
                             neural, pretrain, report)

log = logging.getLogger("motorloop")
STAGES: tuple[ModuleType, ...] = (data, neural, pretrain, musim, musim_openloop, musim_variants,
                                  musim_dynamics, musim_ablation, musim_reaching, dtdm,
                                  dtdm_robot, cross_paradigm, report)


def _steps() -> dict:
    """The steps each stage module lists in its ``__all__``, by name (= rule name)."""
    steps = {}
    for stage in STAGES:
        for name in stage.__all__:
            if name in steps:
                raise RuntimeError(f"step {name} is defined in two stage modules")
            steps[name] = getattr(stage, name)
    return steps


STEPS = _steps()
# the log line of a step that ran torch, before the kernels' name (see run_step)
TORCH_KERNELS = "torch CPU kernels: "


def _cpu_seconds() -> float:
    """User + system CPU seconds of this process and of its finished children so far."""
    own, children = (resource.getrusage(who)
                     for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _peak_rss_mb() -> float:
    """Peak resident memory (MiB, as Snakemake's benchmarks) of this process or of its largest
    finished child, whichever is larger."""
    peak = max(resource.getrusage(who).ru_maxrss
               for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    # ru_maxrss is in KiB on Linux but in bytes on macOS
    return peak / 1024 ** (2 if sys.platform == "darwin" else 1)


def run_step(smk) -> None:
    """Run the step named like the Snakemake rule, logging to the rule's log file."""
    logging.basicConfig(
        level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s",
        handlers=[logging.FileHandler(smk.log[0], mode="w"), logging.StreamHandler(sys.stderr)],
        force=True,
    )
    step = STEPS[smk.rule]
    start, start_cpu = time.perf_counter(), _cpu_seconds()
    # torch, imported by the steps that need it, starts its pool with the rule's threads; a fixed
    # count also keeps its reductions in one order, so the same seed gives the same network
    os.environ["OMP_NUM_THREADS"] = str(smk.threads)
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(smk.threads)
    try:
        # BLAS may use only the rule's threads: oversubscribed cores slow SVDs down 30-50x
        with threadpool_limits(limits=smk.threads):
            step(smk.input, smk.output, dict(smk.params))
    except InputError as exc:
        log.error("%s", exc)
        sys.exit(1)
    except Exception:
        # a bug, not bad input: the traceback goes to the rule's log, where users look first
        log.exception("%s failed", smk.rule)
        raise
    if "torch" in sys.modules:
        # torch picks its CPU kernels by machine (AVX-512, AVX2 or portable), and they round
        # differently: the line says which code path a result came from
        log.info("%s%s", TORCH_KERNELS, sys.modules["torch"].backends.cpu.get_cpu_capability())
    # the run summary (steps.report) times the rules cached between runs from this line:
    # Snakemake does not let a cached rule have a benchmark. CPU time covers the same span as
    # the wall time; the peak memory is the process's whole life (getrusage cannot reset it)
    log.info("%s finished in %.2f s, CPU %.2f s, peak RSS %.1f MB", smk.rule,
             time.perf_counter() - start, _cpu_seconds() - start_cpu, _peak_rss_mb())
