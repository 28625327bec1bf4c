"""A fork server for ``python -m flowlight`` (tests/helpers.py's ``flowlight()``).

Started once per test session, it imports what ``python -m flowlight`` imports (numpy,
scipy, OpenImageIO, pyopencl, moderngl: about a CPU-second) and then, for each request,
forks a child that runs the command exactly as ``python -m flowlight ARGS`` would: the
``flowlight`` package's ``__main__`` run as ``__main__`` (runpy), with the request's
arguments, folder and environment, stdin from /dev/null and stdout and stderr into
files; an uncaught exception prints its traceback and exits 1, and the interpreter
finishes as a process does. The child is a fresh copy of a process that has only
imported modules (no device, thread or file of a command's is open in it).

A request may name a ``script`` instead: the child then runs that file as ``python
SCRIPT ARGS`` would (its folder first on ``sys.path``), after the modules named on the
server's command line (``python tests/cli_server.py altair``) were imported once. A
request's ``limits`` (``{"AS": bytes}``: resource limits by their ``RLIMIT_`` name) are
set in the child first, as a ``preexec_fn`` would set them.

Protocol (one request at a time): a JSON line on stdin,
``{"args": [...], "cwd": ..., "env": {...}, "stdout": PATH, "stderr": PATH}`` (and
optionally ``"script": PATH`` and ``"limits": {...}``); the
server answers ``{"pid": N}`` once the child runs and ``{"returncode": CODE}`` when it
has ended (a negative CODE: killed by that signal, as subprocess reports it).
"""

from __future__ import annotations

import json
import os
import resource
import runpy
import sys

import flowlight.cli  # noqa: F401  what `python -m flowlight` imports before it runs


def child(request: dict) -> None:
    """Become ``python -m flowlight ARGS`` (never returns)."""
    set_limits(request.get("limits", {}))
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    null = os.open(os.devnull, os.O_RDONLY)
    out = os.open(request["stdout"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    err = os.open(request["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    for fd, target in ((null, 0), (out, 1), (err, 2)):
        os.dup2(fd, target)
        os.close(fd)
    sys.stdin, sys.stdout, sys.stderr = open(0, closefd=False), sys.__stdout__, sys.__stderr__
    script = request.get("script")
    if script:
        sys.path[0] = os.path.dirname(os.path.abspath(script))  # as python SCRIPT does
        sys.argv = [script, *request["args"]]
        runpy.run_path(script, run_name="__main__")
    else:
        sys.path[0] = os.getcwd()  # as -m puts the current folder first
        sys.argv = ["-m", *request["args"]]
        runpy.run_module("flowlight", run_name="__main__", alter_sys=True)
    sys.exit(0)


def set_limits(limits: dict[str, int]) -> None:
    """Each resource limit (soft and hard) by its ``RLIMIT_`` name: ``{"AS": bytes}``."""
    for name, value in limits.items():
        resource.setrlimit(getattr(resource, f"RLIMIT_{name}"), (value, value))


def serve(requests, replies: int) -> None:
    for line in requests:
        request = json.loads(line)
        pid = os.fork()
        if pid == 0:
            os.close(replies)
            child(request)
        os.write(replies, (json.dumps({"pid": pid}) + "\n").encode())
        _, status = os.waitpid(pid, 0)
        code = os.waitstatus_to_exitcode(status)
        os.write(replies, (json.dumps({"returncode": code}) + "\n").encode())


if __name__ == "__main__":
    for name in sys.argv[1:]:
        __import__(name)
    replies = os.dup(1)
    os.dup2(2, 1)  # anything else written to stdout goes to the server's stderr
    sys.stdout = sys.stderr
    serve(sys.stdin, replies)
