"""Run the flowlight command line in this process, then write this process's own peak
resident memory (VmHWM: since its exec, so a parent's memory copied into the forked
child never counts) to the file named first. Used by test_refusals.py."""

import sys
from pathlib import Path


def peak_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
    raise RuntimeError("no VmHWM in /proc/self/status")


if __name__ == "__main__":
    out, args = Path(sys.argv[1]), sys.argv[2:]
    from flowlight.cli import main

    try:
        code = main(args)
    finally:
        out.write_text(str(peak_bytes()))
    sys.exit(code)
