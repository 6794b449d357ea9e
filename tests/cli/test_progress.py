"""The CLI's progress bar: quiet when piped, drawn on a terminal once the work has run a while."""

import io
import time

from rich.console import Console

from glare.cli.progress import progress_bar


def _console(terminal: bool) -> tuple[Console, io.StringIO]:
    out = io.StringIO()
    return Console(file=out, force_terminal=terminal, width=100), out


def test_piped_output_gets_no_bar():
    console, out = _console(terminal=False)
    with progress_bar("plan", console=console, delay_s=0.0) as progress:
        time.sleep(0.05)
        for done in range(3):
            progress(done, 3, f"removed p{done}")
    assert out.getvalue() == ""


def test_short_work_on_a_terminal_draws_nothing():
    console, out = _console(terminal=True)
    with progress_bar("plan", console=console, delay_s=60.0) as progress:
        progress(1, 2, "removed p0")
    assert "removed" not in out.getvalue()


def test_long_work_on_a_terminal_shows_count_and_label():
    console, out = _console(terminal=True)
    with progress_bar("plan", console=console, delay_s=0.0) as progress:
        progress(2, 5, "removed bolt")
        time.sleep(0.3)  # the timer thread draws the bar
    drawn = out.getvalue()
    assert "plan" in drawn and "2/5" in drawn and "removed bolt" in drawn


def test_unknown_total_is_accepted():
    console, out = _console(terminal=True)
    with progress_bar("bench", console=console, delay_s=0.0) as progress:
        progress(0, None, "extracting relations")
        time.sleep(0.3)
    assert "extracting relations" in out.getvalue()
