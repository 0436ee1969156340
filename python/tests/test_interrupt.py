"""Runs and studies release the GIL, and Ctrl-C (SIGINT) stops them with KeyboardInterrupt
within a second, not after the work: the library's runs check a cancellation flag every few
thousand control steps while the calling thread runs Python's signal handlers."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

import deadzone

pytestmark = pytest.mark.skipif(os.name != "posix", reason="SIGINT to a subprocess needs POSIX")

LONG_MC = {
    "name": "long",
    "case": "flex",
    "condition": "dzcomp",
    "horizon": 72.0,
    "montecarlo": {"runs": 400, "seed": 1, "vary": [{"field": "deadzone.d_plus", "uniform": [0.1, 0.3]}]},
}


def rate_during(work):
    """The counting rate of a Python thread while `work` runs, against its rate alone."""
    ticks = 0
    done = threading.Event()

    def count():
        nonlocal ticks
        while not done.is_set():
            ticks += 1

    t = threading.Thread(target=count)
    t.start()
    t0, k0 = time.perf_counter(), ticks
    time.sleep(0.2)
    t1, k1 = time.perf_counter(), ticks
    work()
    t2, k2 = time.perf_counter(), ticks
    done.set()
    t.join()
    assert t2 - t1 > 0.05, "the work is too short to tell"
    return (k2 - k1) / (t2 - t1), (k1 - k0) / (t1 - t0)


@pytest.mark.parametrize(
    "work",
    [
        lambda: deadzone.montecarlo(dict(LONG_MC, montecarlo=dict(LONG_MC["montecarlo"], runs=8))),
        # Long enough (a million control steps and more) to be told apart from the thread's
        # own rate on a fast build too.
        lambda: deadzone.compare({"case": "flex", "horizon": 240.0}),
        lambda: deadzone.sweep(
            {"case": "flex", "condition": "dzcomp", "horizon": 240.0,
             "sweep": [{"field": "deadzone.d_plus", "values": [0.1, 0.2, 0.3, 0.4]}]}
        ),
    ],
    ids=["montecarlo", "compare", "sweep"],
)
def test_the_gil_is_released_during_studies(work):
    during, alone = rate_during(work)
    assert during > 0.1 * alone, (during, alone)


def interrupted(code, tmp_path, wait=0.7):
    """Runs `code` in a fresh interpreter, sends SIGINT `wait` s after it says it started,
    and returns (seconds from the signal to the exit, stdout, stderr)."""
    script = tmp_path / "long.py"
    script.write_text(textwrap.dedent(code))
    # A process started in the background by a non-interactive shell (CI) inherits SIGINT
    # ignored, and Python then installs no KeyboardInterrupt handler: give the child the
    # default disposition, as an interactive session has.
    p = subprocess.Popen(
        [sys.executable, str(script)],
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    assert p.stdout.readline().strip() == "started"
    time.sleep(wait)
    assert p.poll() is None, "the work ended before the signal"
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    try:
        out, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.kill()
        raise AssertionError("SIGINT did not stop the work")
    return time.perf_counter() - t0, out, err


def test_ctrl_c_stops_a_long_run_within_a_second(tmp_path):
    # The paper scenario: six runs of 1.8 M control steps, many seconds even in release.
    elapsed, out, err = interrupted(
        """
        import time, deadzone
        print("started", flush=True)
        t0 = time.perf_counter()
        try:
            deadzone.run("paper")
        except KeyboardInterrupt:
            print(f"interrupted after {time.perf_counter() - t0:.2f} s", flush=True)
            raise
        print("finished", flush=True)
        """,
        tmp_path,
    )
    assert "interrupted after" in out and "finished" not in out, (out, err)
    assert "KeyboardInterrupt" in err
    assert elapsed < 1.0, elapsed


def test_ctrl_c_stops_a_study_and_keeps_its_records(tmp_path):
    elapsed, out, err = interrupted(
        f"""
        import deadzone
        print("started", flush=True)
        try:
            deadzone.montecarlo({LONG_MC!r}, out="out")
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            raise
        print("finished", flush=True)
        """,
        tmp_path,
        wait=1.5,
    )
    assert "interrupted" in out and "finished" not in out, (out, err)
    assert elapsed < 1.0, elapsed
    folder = tmp_path / "out" / "long" / "montecarlo"
    # The folder is released (no lock), holds whole records only, and resumes.
    assert not (folder / ".lock").exists()
    files = sorted(p.name for p in (folder / "runs").iterdir()) if (folder / "runs").exists() else []
    assert files in ([], ["records.jsonl"]), files
    text = (folder / "runs" / "records.jsonl").read_text() if files else ""
    assert text == "" or text.endswith("\n"), "a torn line"
    done = [json.loads(line) for line in text.splitlines()]
    assert len({r["study"] for r in done}) <= 1 and len({r["index"] for r in done}) == len(done)
    assert len(done) < 400, "stopped before the end"
