"""Running one command of the ``flowlight`` program, as ``flowlight.cli.main`` and the
windows' stand-alone entry points (``python -m flowlight.apps.paint``, ``.view``) do:
bad input of any kind ends with one line, ``PROG: error: ...``, and exit status 2;
SIGTERM and SIGHUP unwind like Ctrl-C, so that temporary files are removed, and the
line after an interrupt says which outputs were written whole.

May import: :mod:`flowlight.model` (its errors), :mod:`flowlight.io` (the written-files
record).
"""

from __future__ import annotations

import signal
import sys

from flowlight.io.files import Terminated, forget_written, one_line, raise_terminated, written_files
from flowlight.model.errors import FlowlightError


def _interrupted(prog: str, what: str) -> str:
    """The truth about the outputs after an interrupt: which files were replaced."""
    written = written_files()
    if not written:
        return f"{prog}: {what}; no output file was written"
    return one_line(f"{prog}: {what} after writing {', '.join(map(str, written))} (complete)")


def error(message: str, prog: str = "flowlight") -> int:
    """Print ``PROG: error: MESSAGE`` in one line on stderr; exit status 2."""
    print(f"{prog}: error: {one_line(message)}", file=sys.stderr)
    return 2


def run_command(command, args, prog: str = "flowlight") -> int:
    """``command(args)``'s exit status, every failure turned into one line on stderr
    (named by ``prog``) and its status: 2 for bad input, an out-of-memory or an OS
    error; 128 + the signal for Ctrl-C, SIGTERM and SIGHUP."""
    forget_written()
    saved = {s: signal.signal(s, raise_terminated) for s in (signal.SIGTERM, getattr(signal, "SIGHUP", None)) if s is not None}
    try:
        return command(args)
    except FlowlightError as exc:
        return error(str(exc), prog)
    except MemoryError:
        return error("out of memory (the grid is too large for this machine)", prog)
    except OSError as exc:
        return error(f"{exc.filename or '(no file name)'}: {exc.strerror or exc}", prog)
    except KeyboardInterrupt:
        print(_interrupted(prog, "interrupted"), file=sys.stderr)
        return 128 + signal.SIGINT
    except Terminated as exc:
        print(_interrupted(prog, f"stopped by {signal.Signals(exc.signum).name}"), file=sys.stderr)
        return 128 + exc.signum
    finally:
        for s, handler in saved.items():
            signal.signal(s, handler)
