"""Progress bars: drawn on a terminal only, never into a redirected log."""

import io
import os
import pty

from dssa_mujoco.progress import Progress, is_terminal


class Terminal(io.StringIO):
    def isatty(self):
        return True


def draw(stream):
    with Progress(10, 'simulating', stream=stream, delay_s=0.0) as bar:
        for done in range(11):
            bar._last = 0.0         # no throttling between updates
            bar.update(done)
    return stream.getvalue()


def test_a_terminal_gets_the_bar_and_a_log_gets_nothing():
    shown = draw(Terminal())
    assert '\r' in shown and 'simulating [' in shown and '100%' in shown
    assert draw(io.StringIO()) == ''


def test_a_redirected_file_gets_no_carriage_return(tmp_path):
    with open(tmp_path / 'log.txt', 'w') as log:
        assert not is_terminal(log)
        draw_to = Progress(10, 'sweeping', stream=log, delay_s=0.0)
        draw_to.update(5)
        draw_to.close()
    assert '\r' not in (tmp_path / 'log.txt').read_text()


def test_a_pseudo_terminal_is_a_terminal():
    master, slave = pty.openpty()
    try:
        with os.fdopen(slave, 'w', closefd=False) as tty:
            assert is_terminal(tty)
    finally:
        os.close(master)
        os.close(slave)


def test_quiet_is_silent_on_a_terminal_too():
    stream = Terminal()
    bar = Progress(10, 'simulating', stream=stream, delay_s=0.0, enabled=False)
    bar.update(5)
    bar.close()
    assert stream.getvalue() == ''


def test_closed_or_plain_objects_are_not_terminals():
    closed = io.StringIO()
    closed.close()
    assert not is_terminal(closed) and not is_terminal(object())
