"""run_study(): the CLI's summary.json apart from timing; KeyboardInterrupt cancels it."""

import _thread
import json
import signal
import threading
import time

import pytest

import tcpcal
from conftest import REPO

EXACT = REPO / "scenarios" / "exact.toml"
TIMING = {"elapsed_s", "trials_per_s"}


def without_timing(summary):
    return {k: v for k, v in summary.items() if k not in TIMING}


@pytest.mark.parametrize("threads", [1, 2])
def test_a_study_equals_the_cli_summary_apart_from_timing(cli, tmp_path, threads):
    out = tmp_path / "cli"
    cli.run("run", EXACT, "--trials", 4, "--seed", 7, "--threads", threads, "--quiet", "--out", out)
    want = json.loads((out / "summary.json").read_text())
    got = tcpcal.run_study(EXACT, trials=4, seed=7, threads=threads)
    assert TIMING <= set(got)
    assert without_timing(got) == without_timing(want)


def test_a_study_can_write_the_cli_outputs(tmp_path):
    got = tcpcal.run_study(EXACT, trials=2, threads=1, out=tmp_path)
    written = json.loads((tmp_path / "summary.json").read_text())
    assert without_timing(written) == without_timing(got)
    assert (tmp_path / "summary.md").exists() and (tmp_path / "scenario.used.toml").exists()


def test_keyboard_interrupt_stops_a_study_and_writes_nothing(tmp_path):
    # Python's own SIGINT handler, whatever the test run inherited: a process started with
    # SIGINT ignored (`nohup`, a background job) gets no KeyboardInterrupt from
    # interrupt_main, and the study would run all its trials.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(1.0, _thread.interrupt_main)
    timer.start()
    start = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            tcpcal.run_study(EXACT, trials=10_000_000, threads=2, out=tmp_path)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert time.monotonic() - start < 30.0
    assert not (tmp_path / "summary.json").exists()


def test_the_gil_is_released_while_a_study_runs():
    finished = threading.Event()
    worker = threading.Thread(target=lambda: (tcpcal.run_study(EXACT, trials=300, threads=1), finished.set()))
    worker.start()
    ticks = 0
    while not finished.is_set():  # with the GIL held by the study, this loop could not run
        ticks += 1
        time.sleep(0.002)
    worker.join()
    assert ticks >= 20
