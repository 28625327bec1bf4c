"""Where the suite's CPU time goes: an opt-in pytest plugin (``FLOWLIGHT_CPU_PROFILE=1``).

tests/conftest.py registers :class:`CpuProfile` when ``FLOWLIGHT_CPU_PROFILE`` is set:
``1`` writes the table to ``build/cpu-profile.tsv`` (any other value: that path) and
prints the costliest files, tests and shared fixtures at the end of the run.

CPU time here is user plus system time, as ``time make test`` counts it, of this
process (every thread: PoCL's workers too), of its children that were reaped, and of
every descendant still alive (read from ``/proc/PID/stat``: its own time and that of
the children it reaped). So a command forked by tests/cli_server.py, the Xvfb server
or a Jupyter kernel counts in the test during which it ran, not only when the server
or kernel is reaped at the session's end; a process that is orphaned (re-parented
away from this process tree) stops being counted, as ``time`` never counts it, which
shows as a negative figure where it leaves. Each test's setup, call and
teardown are measured apart; a session, package, module or class fixture's set-up is
also listed on its own (it lands in the setup of the first test that asks for it), and
``exclusive`` is a test's time without those shared set-ups. Collection (importing a
test module) counts in its file. Resolution: the kernel's clock tick (10 ms) for
descendants, microseconds for this process.
"""

from __future__ import annotations

import os
import resource
import sys
from collections import defaultdict
from pathlib import Path

import pytest

ENV = "FLOWLIGHT_CPU_PROFILE"
_TICK = os.sysconf("SC_CLK_TCK")


def _descendants_cpu(root: int) -> float:
    """CPU seconds of the live descendants of ``root``: each one's own time plus that
    of the children it reaped."""
    parent: dict[int, int] = {}
    times: dict[int, float] = {}
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat", "rb") as file:
                stat = file.read()
        except OSError:  # ended meanwhile
            continue
        fields = stat[stat.rindex(b")") + 2:].split()
        pid = int(name)
        parent[pid] = int(fields[1])
        times[pid] = sum(int(x) for x in fields[11:15]) / _TICK  # utime stime cutime cstime
    total = 0.0
    for pid in times:
        ancestor, seen = parent.get(pid), 0
        while ancestor and ancestor != root and seen < 64:
            ancestor, seen = parent.get(ancestor), seen + 1
        if ancestor == root:
            total += times[pid]
    return total


def cpu_seconds() -> float:
    """User plus system seconds of this process, its reaped children and its live
    descendants, so far."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    reaped = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + reaped.ru_utime + reaped.ru_stime + _descendants_cpu(os.getpid())


class CpuProfile:
    """The plugin: per test (setup, call, teardown), per shared fixture, per file."""

    def __init__(self, config: pytest.Config, target: Path):
        self.config = config
        self.target = target
        self.startup = cpu_seconds()  # the interpreter, pytest and the conftest's imports
        self.phases: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
        self.shared_in: dict[str, float] = defaultdict(float)  # shared fixture set-ups inside a test
        self.fixtures: list[tuple[str, str, str, float]] = []  # (scope, name, first test, seconds)
        self.collect: dict[str, float] = defaultdict(float)
        self.first = self.last = 0.0
        self._current: str | None = None
        self._fixture_stack: list[float] = []

    # -- measuring ---------------------------------------------------------------
    @pytest.hookimpl(wrapper=True)
    def pytest_make_collect_report(self, collector):
        start = cpu_seconds()
        try:
            return (yield)
        finally:
            if isinstance(collector, pytest.Module):
                self.collect[collector.nodeid] += cpu_seconds() - start

    def pytest_sessionstart(self, session):
        self.first = cpu_seconds()

    def _phase(self, item, phase):
        self._current = item.nodeid
        start = cpu_seconds()
        try:
            return (yield)
        finally:
            self.phases[item.nodeid][phase] += cpu_seconds() - start
            self._current = None

    @pytest.hookimpl(wrapper=True)
    def pytest_runtest_setup(self, item):
        return (yield from self._phase(item, "setup"))

    @pytest.hookimpl(wrapper=True)
    def pytest_runtest_call(self, item):
        return (yield from self._phase(item, "call"))

    @pytest.hookimpl(wrapper=True)
    def pytest_runtest_teardown(self, item, nextitem):
        return (yield from self._phase(item, "teardown"))

    @pytest.hookimpl(wrapper=True)
    def pytest_fixture_setup(self, fixturedef, request):
        self._fixture_stack.append(0.0)
        start = cpu_seconds()
        try:
            return (yield)
        finally:
            spent = cpu_seconds() - start
            inner = self._fixture_stack.pop()
            if self._fixture_stack:
                self._fixture_stack[-1] += spent
            if fixturedef.scope != "function":
                self.fixtures.append((fixturedef.scope, fixturedef.argname, self._current or "?", spent - inner))
                if self._current is not None and not self._fixture_stack:
                    self.shared_in[self._current] += spent

    # -- reporting ---------------------------------------------------------------
    def rows(self):
        """(test, setup, call, teardown, total, exclusive), costliest first."""
        out = []
        for test, phase in self.phases.items():
            total = sum(phase.values())
            out.append((test, phase["setup"], phase["call"], phase["teardown"], total, total - self.shared_in[test]))
        return sorted(out, key=lambda row: -row[4])

    def by_file(self, rows):
        files: dict[str, list[float]] = defaultdict(lambda: [0.0, 0.0, 0.0, 0])
        for test, *_, total, exclusive in rows:
            entry = files[test.split("::")[0]]
            entry[1] += total
            entry[2] += exclusive
            entry[3] += 1
        for module, seconds in self.collect.items():
            files[module][0] += seconds
        return sorted(files.items(), key=lambda kv: -(kv[1][0] + kv[1][1]))

    @pytest.hookimpl(trylast=True)
    def pytest_terminal_summary(self, terminalreporter):
        self.last = cpu_seconds()
        rows = self.rows()
        files = self.by_file(rows)
        accounted = sum(r[4] for r in rows) + sum(self.collect.values())
        lines = [f"# flowlight CPU profile (user+sys s, this process, its reaped children, live descendants)",
                 f"# start-up before the session: {self.startup:.2f} s; session: {self.last - self.first:.2f} s, "
                 f"of which tests {sum(r[4] for r in rows):.2f} s, collection {sum(self.collect.values()):.2f} s, "
                 f"elsewhere {self.last - self.first - accounted:.2f} s",
                 "kind\tname\tcollect\tsetup\tcall\tteardown\ttotal\texclusive\ttests"]
        for name, (collect, total, exclusive, count) in files:
            lines.append(f"file\t{name}\t{collect:.3f}\t\t\t\t{collect + total:.3f}\t{collect + exclusive:.3f}\t{count}")
        for scope, name, first, seconds in sorted(self.fixtures, key=lambda f: -f[3]):
            lines.append(f"fixture\t{name} ({scope}, first in {first})\t\t{seconds:.3f}\t\t\t{seconds:.3f}\t\t")
        for test, setup, call, teardown, total, exclusive in rows:
            lines.append(f"test\t{test}\t\t{setup:.3f}\t{call:.3f}\t{teardown:.3f}\t{total:.3f}\t{exclusive:.3f}\t1")
        self.target.parent.mkdir(parents=True, exist_ok=True)
        self.target.write_text("\n".join(lines) + "\n")

        write = terminalreporter.write_line
        terminalreporter.section("CPU profile (user+sys seconds, children included)")
        write(lines[1][2:])
        write(f"{'collect':>8} {'tests':>8} {'excl.':>8} {'n':>5}  file")
        for name, (collect, total, exclusive, count) in files[:15]:
            write(f"{collect:8.2f} {total:8.2f} {exclusive:8.2f} {count:5d}  {name}")
        shared = [f for f in sorted(self.fixtures, key=lambda f: -f[3]) if f[3] >= 0.2][:10]
        if shared:
            write("shared fixtures (set-up):")
            for scope, name, first, seconds in shared:
                write(f"{seconds:8.2f}  {name} ({scope}), first in {first}")
        write(f"{'setup':>8} {'call':>8} {'teardown':>8} {'excl.':>8}  test")
        for test, setup, call, teardown, total, exclusive in rows[:25]:
            write(f"{setup:8.2f} {call:8.2f} {teardown:8.2f} {exclusive:8.2f}  {test}")
        write(f"the whole table: {self.target}")


def register(config: pytest.Config) -> None:
    """Register the plugin if ``FLOWLIGHT_CPU_PROFILE`` asks for it (tests/conftest.py)."""
    value = os.environ.get(ENV)
    if not value:
        return
    if not sys.platform.startswith("linux"):
        raise pytest.UsageError(f"{ENV}: the profile reads /proc, so it runs on Linux only")
    target = Path(config.rootpath, "build", "cpu-profile.tsv") if value == "1" else Path(value)
    config.pluginmanager.register(CpuProfile(config, target), "flowlight-cpu-profile")
