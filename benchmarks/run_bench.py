"""Standalone benchmark: the same as ``flowlight bench``.

    .venv/bin/python benchmarks/run_bench.py --quick
    .venv/bin/python benchmarks/run_bench.py --json benchmarks/results.json --doc docs/benchmarks.md
    .venv/bin/python benchmarks/run_bench.py --from-json benchmarks/results.json --doc docs/benchmarks.md

(``PYTHONPATH=.`` only where flowlight is not installed.) Options: ``--help``.
"""

import argparse
import sys

from flowlight.apps import bench
from flowlight.model.errors import FlowlightError


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="run_bench.py", description="flowlight's backends against the memory floor")
    bench.add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return bench.run(args)
    except FlowlightError as exc:
        print(f"run_bench.py: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
