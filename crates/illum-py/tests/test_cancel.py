"""Ctrl-C stops a render; the GIL is released while it runs."""

import _thread
import signal
import threading
import time

import pytest

import illum


@pytest.fixture(autouse=True)
def python_handles_sigint():
    # Python installs its Ctrl-C handler only when SIGINT is not ignored at start-up, and a
    # shell ignores SIGINT in the commands it starts in the background (`cmd &`), where
    # `_thread.interrupt_main` then does nothing. These tests are about illum, not about how
    # they were launched: give them Python's handler, and put the old one back.
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_ctrl_c_cancels_a_render():
    # A render of minutes; the interrupt comes as Ctrl-C's does (SIGINT's handler, which
    # raises KeyboardInterrupt in the main thread).
    scene = illum.Scene.phong_grid()
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as e:
            illum.render(scene, width=8000, height=8000, samples=4)
    finally:
        timer.cancel()
    message = str(e.value)
    assert message.startswith("the render was cancelled after ")
    done, rows = (int(w) for w in message.split("after ")[1].split(" rows")[0].split(" of "))
    assert rows == 8000 and done < rows       # stopped: most rows never started


def test_ctrl_c_cancels_passes():
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt, match="the render was cancelled after"):
            illum.render(illum.Scene.phong_grid(), width=6000, height=6000, samples=4,
                         passes=["s0"])
    finally:
        timer.cancel()


def test_the_gil_is_released_while_rendering():
    scene = illum.Scene.phong_grid()
    times = {}

    def render():
        times["start"] = time.monotonic()
        illum.render(scene, width=6000, height=6000)
        times["end"] = time.monotonic()

    worker = threading.Thread(target=render)
    worker.start()
    while "start" not in times:
        time.sleep(0.001)
    time.sleep(0.05)
    # This thread ran Python again (which needs the GIL) while the render was still going.
    woke = time.monotonic()
    worker.join()
    assert woke < times["end"]
