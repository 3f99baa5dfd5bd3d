"""The progress bar of long runs: on stderr, silent when off and for short runs."""
import time

import pytest

from scene.progress import bar

pytest.importorskip("tqdm")


def test_a_disabled_bar_writes_nothing(capsys):
    meter = bar(1.0, "ancf statics", "load", enabled=False, delay=0.0)
    meter.update_to(1.0, newton=3)
    meter.close()
    assert capsys.readouterr() == ("", "")


def test_a_run_shorter_than_the_delay_stays_silent(capsys):
    meter = bar(1.0, "ancf statics", "load", enabled=True, delay=60.0)
    for value in (0.25, 0.5, 1.0):
        meter.update_to(value, newton=4)
        time.sleep(0.12)                   # past tqdm's mininterval: only the delay holds it back
    meter.close()
    assert capsys.readouterr() == ("", "")


def test_a_long_run_shows_value_newton_iterations_on_stderr_only(capsys):
    meter = bar(2.0, "ancf dynamics", "s", enabled=True, delay=0.0)
    time.sleep(0.12)
    meter.update_to(1.0, newton=17)
    time.sleep(0.12)
    meter.update_to(5.0, newton=30)        # clipped to the total
    meter.close()
    out, err = capsys.readouterr()
    assert out == "" and "ancf dynamics" in err and "newton=17" in err and "2/2 s" in err
