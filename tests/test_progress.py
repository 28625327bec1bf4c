"""The progress of a run tells the truth: on a terminal, a run to a tolerance shows the
error falling towards it, a terminal of no width gets plain lines, and the bar's text."""

from __future__ import annotations

import os
import re
import select
import subprocess
import sys


def _on_a_terminal(args, width: int | None, env=None, timeout=120) -> tuple[str, str, int]:
    """Run flowlight with stderr on a pseudo-terminal (``width`` columns, or no size set)."""
    import fcntl
    import pty
    import struct
    import termios

    master, slave = pty.openpty()
    if width is not None:
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, width, 0, 0))
    full_env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}
    full_env.update(env or {})
    proc = subprocess.Popen([sys.executable, "-m", "flowlight", *map(str, args)], stdout=subprocess.PIPE, stderr=slave, env=full_env)
    os.close(slave)
    seen = b""
    while True:
        ready = select.select([master], [], [], 0.2)[0]
        if ready:
            try:
                chunk = os.read(master, 65536)
            except OSError:
                break
            if not chunk:
                break
            seen += chunk
        elif proc.poll() is not None:
            break
    stdout = proc.stdout.read().decode()
    proc.wait(timeout=timeout)
    os.close(master)
    return seen.decode(errors="replace"), stdout, proc.returncode


def test_a_run_to_a_tolerance_shows_the_error_falling_towards_it():
    seen, stdout, rc = _on_a_terminal(["run", "builtin:room", "--tolerance", "1e-5"], width=100)
    assert rc == 0
    assert "stopped by tolerance" in stdout
    assert "/200000" not in seen  # not a count towards --max-iterations
    frames = [f for f in re.split(r"[\r\n]", seen) if "est. error" in f]
    assert frames, seen
    assert all("-> 1e-05" in f for f in frames), frames
    assert any(re.search(r"\d+%\|.*\|.*\d+(\.\d+)? ?s left", f) for f in frames), frames
    assert all(len(f.rstrip()) <= 100 for f in frames)


def test_a_terminal_with_no_width_gets_plain_lines():
    seen, stdout, rc = _on_a_terminal(["run", "builtin:maze", "--iterations", "20000"], width=None)
    assert rc == 0 and stdout.startswith("maze: 20000 iterations")
    lines = [line for line in seen.splitlines() if line.strip()]
    assert lines and all(line.startswith("maze: ") and "\r" not in line for line in lines), seen
    assert any(re.search(r"maze: \d+ of 20000 iterations", line) for line in lines), seen


def test_the_bar_text_from_a_fake_terminal(monkeypatch):
    import io

    from flowlight.apps.progress import ToleranceProgress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setenv("COLUMNS", "72")
    now = [0.0]
    stream = Terminal()
    bar = ToleranceProgress("room", 1e-3, stream=stream, clock=lambda: now[0])
    now[0] = 1.0
    bar.progress(100, float("inf"), float("nan"))  # no estimate yet
    assert stream.getvalue().split("\r")[-1].startswith("room: 100 iterations, estimating the error (tolerance 1e-03)")
    now[0] = 2.0
    bar.progress(200, 1e-1, 0.99)  # the first estimate: 0% of the way in log scale
    assert "  0%|" in stream.getvalue().split("\r")[-1]
    now[0] = 3.0
    bar.progress(300, 1e-2, 0.99)  # half way from 1e-1 to 1e-3 on a log scale
    frame = stream.getvalue().split("\r")[-1]
    assert frame.startswith("room: est. error 1.0e-02 -> 1e-03") and " 50%|" in frame, frame
    # left: log(1e-3 / 1e-2) / log(0.99) = 229 iterations at (3 s / 300 iterations) = 2.3 s
    assert "2.3 s left" in frame, frame
    assert len(frame) <= 71  # the last column is left free: it would wrap on some terminals
    now[0] = 3.05
    bar.progress(310, 5e-3, 0.99)  # within tqdm's interval of the last frame: not drawn
    assert stream.getvalue().split("\r")[-1] == frame
    bar.close()
    assert stream.getvalue().endswith("\r" + " " * 71 + "\r")  # the bar leaves no trace



def test_plain_lines_from_a_fake_terminal_of_unknown_width(monkeypatch):
    import io

    from flowlight.apps.progress import LINE_INTERVAL, IterationProgress

    class Terminal(io.StringIO):  # no fileno: its size is unknown
        def isatty(self):
            return True

    monkeypatch.delenv("COLUMNS", raising=False)
    now = [0.0]
    stream = Terminal()
    shown = IterationProgress("maze", 1000, stream=stream, clock=lambda: now[0])
    for done in (100, 200, 300):
        now[0] += LINE_INTERVAL / 2  # every other call is due
        shown.progress(done, 1000)
    shown.close()
    assert "\r" not in stream.getvalue()
    lines = stream.getvalue().splitlines()
    # the first line as tqdm starts, then one an interval; closing adds nothing
    assert lines == ["maze: 0 of 1000 iterations (0%), ? left", "maze: 200 of 1000 iterations (20%), 8.0 s left"], lines
