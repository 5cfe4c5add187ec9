"""How long `snakemake --cores 2` takes on a finished run (target: under 5 s).

Runs the tiny profile once in a temporary folder, then times three repeat invocations, which
must each report that there is nothing to be done. Prints ours, the target and the ratio.

    python bench/bench_noop_rerun.py [--profile profiles/tiny.yaml]
"""

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 5.0


def snakemake(workdir, profile):
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"),
           "--directory", str(workdir), "--configfile", str(ROOT / profile), "--cores", "2"]
    return subprocess.run(cmd, capture_output=True, text=True, check=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--profile", default="profiles/tiny.yaml")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as workdir:
        snakemake(workdir, args.profile)
        times = []
        for _ in range(3):
            start = time.perf_counter()
            result = snakemake(workdir, args.profile)
            times.append(time.perf_counter() - start)
            assert "Nothing to be done" in result.stdout + result.stderr
    ours = min(times)
    print(f"no-op rerun ({args.profile}): ours {ours:.2f} s, target {TARGET_S:.1f} s, "
          f"ratio target/ours {TARGET_S / ours:.1f}x")


if __name__ == "__main__":
    main()
