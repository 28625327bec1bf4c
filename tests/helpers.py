"""Helpers the test modules share: the one ``flowlight`` command runner and the one
tolerance comparison with a report of the worst value.

(The session's fixtures are in conftest.py; the Xvfb display and ``wait_for`` are in
display.py.)"""

from __future__ import annotations

import atexit
import itertools
import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

DEADLINE = 120
"""Seconds a flowlight command may take before the runner calls it a hang."""


EXEC_ENV = "FLOWLIGHT_TEST_EXEC"
"""Set to 1, :func:`flowlight` execs a fresh interpreter for every command instead of
forking one from tests/cli_server.py (to tell the two apart when a test fails)."""

_servers: dict[tuple[str, ...], subprocess.Popen] = {}


def _fork_server(preload: tuple[str, ...] = ()) -> subprocess.Popen:
    """The session's tests/cli_server.py with these modules imported, started on first
    use, ended at exit."""
    server = _servers.get(preload)
    if server is None or server.poll() is not None:
        server = subprocess.Popen([sys.executable, str(Path(__file__).with_name("cli_server.py")), *preload],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
        atexit.register(_stop, server)
        _servers[preload] = server
    return server


def _stop(server: subprocess.Popen) -> None:
    """End a server as it ends on its own (its input closed) and wait for it, so that
    its CPU time and its children's count in this process's (``time make test``)."""
    server.stdin.close()
    try:
        server.wait(timeout=30)
    except subprocess.TimeoutExpired:
        server.kill()
        server.wait()


def _reply(server: subprocess.Popen, deadline: float | None) -> dict:
    wait = None if deadline is None else max(0.0, deadline - time.monotonic())
    if not select.select([server.stdout], [], [], wait)[0]:
        raise subprocess.TimeoutExpired("flowlight", wait)
    line = server.stdout.readline()
    assert line, "tests/cli_server.py ended"
    return json.loads(line)


def _forked(args, cwd, env, timeout, script=None, preload=(), limits=None) -> tuple[int, str, str]:
    server = _fork_server(tuple(preload))
    with tempfile.TemporaryDirectory(prefix="flowlight-cli-") as folder:
        out, err = Path(folder) / "stdout", Path(folder) / "stderr"
        request = {"args": args, "cwd": str(cwd or os.getcwd()), "env": env, "stdout": str(out), "stderr": str(err)}
        if script is not None:
            request["script"] = str(script)
        if limits:
            request["limits"] = limits
        server.stdin.write(json.dumps(request) + "\n")
        server.stdin.flush()
        pid = _reply(server, None)["pid"]
        try:
            code = _reply(server, time.monotonic() + timeout)["returncode"]
        except subprocess.TimeoutExpired:
            os.kill(pid, signal.SIGKILL)
            _reply(server, None)
            raise
        return code, out.read_text(errors="replace"), err.read_text(errors="replace")


def _environment(env: dict | None) -> dict[str, str]:
    """This process's environment with ``env``'s names added, those it maps to None
    left out."""
    full = dict(os.environ, **(env or {}))
    return {name: value for name, value in full.items() if value is not None}


def flowlight(*args, cwd=None, env=None, timeout=DEADLINE, preexec=None, preload=()) -> subprocess.CompletedProcess:
    """Run ``python -m flowlight ARGS`` in a child process, as a user would: its exit
    status, stdout and stderr (text). ``env`` adds to this process's environment;
    ``preexec`` runs in the child before the exec (tests/smallfs.py's mounts); a name
    ``env`` maps to None is left out of the child's environment (``DISPLAY``). A child
    that outlives ``timeout`` is killed and the test fails, naming the command.

    The child is forked from tests/cli_server.py, which has imported flowlight's modules
    once for the session (a CPU-second saved a command), and the ``preload`` modules too
    (a command that imports them itself: ``("altair",)`` for the study, whose charts
    need it, 2 to 3 CPU-s an import), and runs the command as ``python -m flowlight``
    does; with ``preexec`` (or FLOWLIGHT_TEST_EXEC=1) it is a fresh interpreter."""
    full_env = _environment(env)
    words = [str(a) for a in args]
    command = [sys.executable, "-m", "flowlight", *words]
    try:
        if preexec is None and os.environ.get(EXEC_ENV) != "1":
            code, stdout, stderr = _forked(words, cwd, full_env, timeout, preload=preload)
        else:
            proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd,
                                    env=full_env, preexec_fn=preexec)
            try:
                stdout, stderr = proc.communicate(timeout=timeout)
            finally:
                proc.kill()
                proc.wait()
            code = proc.returncode
    except subprocess.TimeoutExpired:
        pytest.fail(f"flowlight {' '.join(words)} did not finish in {timeout} s (a hang)")
    return subprocess.CompletedProcess(command, code, stdout, stderr)


def python_script(script, *args, cwd=None, env=None, timeout=DEADLINE, preload=(), limits=None) -> subprocess.CompletedProcess:
    """Run ``python SCRIPT ARGS`` as :func:`flowlight` runs a command: forked from a
    tests/cli_server.py that has imported flowlight and the ``preload`` modules once (a
    fresh interpreter with FLOWLIGHT_TEST_EXEC=1); its exit status, stdout and stderr.
    ``env`` as for :func:`flowlight`; ``limits``: resource limits set in the child
    before it runs, by their ``RLIMIT_`` names (``{"AS": 6 * 2**30}``)."""
    full_env = _environment(env)
    words = [str(a) for a in args]
    command = [sys.executable, str(script), *words]
    try:
        if os.environ.get(EXEC_ENV) != "1":
            code, stdout, stderr = _forked(words, cwd, full_env, timeout, script=script, preload=preload, limits=limits)
        else:
            from cli_server import set_limits

            done = subprocess.run(command, capture_output=True, text=True, cwd=cwd, env=full_env, timeout=timeout,
                                  preexec_fn=(lambda: set_limits(limits)) if limits else None)
            code, stdout, stderr = done.returncode, done.stdout, done.stderr
    except subprocess.TimeoutExpired:
        pytest.fail(f"python {script} {' '.join(words)} did not finish in {timeout} s (a hang)")
    return subprocess.CompletedProcess(command, code, stdout, stderr)


def assert_close(actual, expected, *, rtol: float, atol: float, what: str, where=None):
    """Every value within ``atol + rtol * |expected|``; else say how many differ, the
    worst index (and, given ``where``, the point of its first axis there), both values
    and the relative error."""
    actual = np.asarray(actual, np.float64)
    expected = np.asarray(expected, np.float64)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    error = np.abs(actual - expected)
    excess = error - (atol + rtol * np.abs(expected))
    bad = ~(excess <= 0)  # a NaN on either side counts as a difference
    if bad.any():
        worst = np.unravel_index(np.argmax(np.where(bad, np.nan_to_num(excess, nan=np.inf), -np.inf)), error.shape)
        at = "" if where is None or not worst else f" at {np.asarray(where)[worst[0]]}"
        raise AssertionError(
            f"{what}: {int(bad.sum())} of {bad.size} values differ beyond atol={atol:g} rtol={rtol:g}; worst at "
            f"{tuple(int(i) for i in worst)}{at}: {actual[worst]!r} vs {expected[worst]!r} "
            f"(relative {error[worst] / max(abs(expected[worst]), 1e-300):.3g})"
        )


def covering(factors, strength, among=None):
    """A small set of cases (of ``among``, else of every combination) that covers every
    combination of ``strength`` factor values (greedy), so that each case compiles its
    own shader or kernel variant and a file stays within its time budget with a cold cache."""
    values = list(factors.values())
    full = list(itertools.product(*values)) if among is None else list(among)
    groups = list(itertools.combinations(range(len(values)), strength))

    def tuples(case):
        return {(g, tuple(case[i] for i in g)) for g in groups}

    covers = [tuples(case) for case in full]  # made once: the loop below is the file's collection time
    uncovered = set().union(*covers)
    chosen = []
    while uncovered:
        best = max(range(len(full)), key=lambda i: len(covers[i] & uncovered))  # the first best, as ever
        chosen.append(full[best])
        uncovered -= covers[best]
    return chosen
