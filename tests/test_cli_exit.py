"""How the `gcs-planner` process ends (`cli.run`): its exit handlers run, its output arrives
whole, its exit code is the verb's, and a thread still at work is waited for."""

from __future__ import annotations

import json
import subprocess
import sys

RUN = "from gcs_planner.cli import run; run()"


def _run(prelude: str, *argv: str) -> subprocess.CompletedProcess:
    code = f"import sys; sys.argv = ['gcs-planner', *{list(argv)!r}]\n{prelude}\n{RUN}\n"
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_exit_handlers_run_and_the_output_arrives_whole():
    done = _run("import atexit; atexit.register(lambda: print('handler ran', file=sys.stderr))", "scenarios", "--json")
    assert done.returncode == 0, done.stderr
    assert "default" in {s["name"] for s in json.loads(done.stdout)}
    assert done.stderr.strip().splitlines()[-1] == "handler ran"


def test_exit_code_is_the_verbs():
    done = _run("", "plan", "no-such-scenario.toml")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["gcs-planner: error: no-such-scenario.toml: no such scenario file"]


def test_a_running_thread_is_waited_for():
    """A thread that is still at work when the verb has returned: it waits for the main thread to
    end (the normal exit's `threading._shutdown` lets it through, then joins it), so it is alive
    whatever the machine's speed, and its line can only come if the exit waited for it. (It used
    to sleep 0.5 s, which a loaded machine's slower verb outlasted: the thread was done first.)"""
    prelude = ("import threading\n"
               "threading.Thread(target=lambda: (threading.main_thread().join(), print('thread finished', flush=True)))"
               ".start()")
    done = _run(prelude, "scenarios")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "thread finished"


def test_a_stream_closed_from_the_start_is_no_error():
    """Started with stdout closed (`>&-`, some supervisors): Python has no sys.stdout at all;
    the verb's exit code stands and no traceback appears."""
    import os

    code = f"import sys; sys.argv = ['gcs-planner', 'scenarios']\n{RUN}\n"
    done = subprocess.run([sys.executable, "-c", code], stdout=None, stderr=subprocess.PIPE, text=True, timeout=120,
                          preexec_fn=lambda: os.close(1))
    assert done.returncode == 0
    assert "Traceback" not in done.stderr, done.stderr
