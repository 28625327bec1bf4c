"""``make lessons`` starts for anyone: as root (``--allow-root``) and as a normal user,
without a browser where there is no display, and with the lessons opening as notebooks
(jupytext's "Jupytext Notebook" as the default viewer of ``.py`` files, from the
project's own jupyterlab/settings/overrides.json, which also turns off the news toast),
their figures written to out/lessons/.

The server is started exactly as ``make lessons`` starts it (the same make target, with
``LAB_OPTIONS`` adding only a free port and a known token), asked through its REST API
for a lesson as a notebook and for the viewer setting, and stopped. Jupyter's own
folders (config, data, runtime) are a scratch folder's, so that nothing in the user's
home is read or written."""

from __future__ import annotations

import json
import os
import secrets
import select
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from flowlight.apps.lessons import lesson_files

ROOT = Path(__file__).resolve().parents[1]
VENV = Path(sys.executable).parent.parent
"""The environment the tests run in: make's ``VENV`` (its ``bin/jupyter`` is the one started)."""
STARTUP = 60
"""Seconds the server may take to say it is running before the test calls it a hang."""


def _make(*args: str, env: dict) -> list[str]:
    # -o: never rebuild the environment from a test (the set-up stamp counts as made)
    return ["make", "--no-print-directory", "-C", str(ROOT), "-o", f"{VENV}/.flowlight-installed", f"VENV={VENV}", *args]


def _scratch_env(tmp_path: Path, **more) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    for name in ("JUPYTER_CONFIG_DIR", "JUPYTER_DATA_DIR", "JUPYTER_RUNTIME_DIR", "JUPYTERLAB_SETTINGS_DIR", "JUPYTERLAB_WORKSPACES_DIR"):
        env[name] = str(tmp_path / name.lower())
    env.update(more)
    return env


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _get(url: str, token: str, server: subprocess.Popen, said) -> dict:
    """The JSON at ``url``. A refused connection is asked again while the server still
    runs (it may print its address a moment before it answers, on a loaded machine),
    up to STARTUP seconds; a server that stopped fails the test with what it said."""
    request = urllib.request.Request(url, headers={"Authorization": f"token {token}"})
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))  # 127.0.0.1 directly, never a proxy
    deadline = time.monotonic() + STARTUP
    while True:
        try:
            with opener.open(request, timeout=STARTUP) as response:
                return json.load(response)
        except urllib.error.URLError as exc:
            if not isinstance(exc.reason, ConnectionRefusedError):
                raise
            if server.poll() is not None:
                pytest.fail(f"make lessons stopped (status {server.returncode}) after saying it ran:\n{said()}")
            assert time.monotonic() < deadline, f"{url}: connection refused for {STARTUP} s:\n{said()}"
            time.sleep(0.2)


@pytest.mark.parametrize("display", [None, ":99"])
def test_make_lessons_options_follow_the_user_and_the_display(tmp_path, display):
    """The command ``make lessons`` runs (make -n): --allow-root exactly when run as root,
    --no-browser exactly when DISPLAY is unset, the project's settings folder always."""
    env = _scratch_env(tmp_path, **({"DISPLAY": display} if display else {}))
    command = subprocess.run(_make("-n", "lessons", env=env), env=env, capture_output=True, text=True, timeout=STARTUP, check=True).stdout
    assert ("--allow-root" in command) == (os.geteuid() == 0), command
    assert ("--no-browser" in command) == (display is None), command
    assert f"--LabApp.app_settings_dir=\"{ROOT}/jupyterlab/settings\"" in command, command
    # the figures of a lesson run in JupyterLab (whose kernels start in lessons/) go to out/lessons/, not lessons/out/
    assert f'FLOWLIGHT_LESSON_OUT="${{FLOWLIGHT_LESSON_OUT:-{ROOT}/out/lessons}}"' in command, command


def test_make_lessons_serves_a_lesson_as_a_notebook(tmp_path):
    port, token = _free_port(), secrets.token_hex(16)
    env = _scratch_env(tmp_path, LAB_OPTIONS=f"--ServerApp.port={port} --ServerApp.port_retries=0 --ServerApp.ip=127.0.0.1 --IdentityProvider.token={token}")
    server = subprocess.Popen(_make("lessons", env=env), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    said, reader = "", None
    try:
        # wait on what the server reports: its address once it is listening
        deadline = time.monotonic() + STARTUP
        while f"127.0.0.1:{port}/lab" not in said:
            assert time.monotonic() < deadline, f"make lessons said nothing of port {port} in {STARTUP} s:\n{said}"
            if select.select([server.stderr], [], [], 1.0)[0]:
                chunk = os.read(server.stderr.fileno(), 65536).decode(errors="replace")
                if not chunk:  # its stderr closed: it stopped
                    pytest.fail(f"make lessons stopped (status {server.wait(timeout=STARTUP)}):\n{said}")
                said += chunk
        base = f"http://127.0.0.1:{port}"
        lesson = lesson_files(ROOT / "lessons")[0].name
        heard = [said]
        # keep reading what the server says, so that a full pipe never stalls it
        reader = threading.Thread(target=lambda: [heard.append(line.decode(errors="replace")) for line in server.stderr], daemon=True)
        reader.start()
        model = _get(f"{base}/api/contents/{lesson}?type=notebook", token, server, lambda: "".join(heard))
        assert model["type"] == "notebook" and model["format"] == "json", {k: model[k] for k in ("type", "format")}
        cells = model["content"]["cells"]
        assert len(cells) > 3 and {c["cell_type"] for c in cells} >= {"code", "markdown"}
        viewers = _get(f"{base}/lab/api/settings/@jupyterlab/docmanager-extension:plugin", token, server, lambda: "".join(heard))
        assert viewers["schema"]["properties"]["defaultViewers"]["default"].get("python") == "Jupytext Notebook"
        # no news toast over the lesson on the projector, nothing fetched from the network
        news = _get(f"{base}/lab/api/settings/@jupyterlab/apputils-extension:notification", token, server, lambda: "".join(heard))
        assert (news["schema"]["properties"]["fetchNews"]["default"], news["schema"]["properties"]["checkForUpdates"]["default"]) == ("false", False)
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait()
        if reader is not None:
            reader.join(timeout=STARTUP)  # the pipe closes with the server
        server.stderr.close()
