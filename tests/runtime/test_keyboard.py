"""Keyboard commands of ``myotact run`` on a real pseudo-terminal."""
from __future__ import annotations

import os
import pty
import sys
import time

from myotact.runtime.keyboard import Keyboard


def test_keys_become_commands_and_the_terminal_is_restored(monkeypatch):
    import termios

    master, slave = pty.openpty()
    tty_in = os.fdopen(slave, "r")
    monkeypatch.setattr(sys, "stdin", tty_in)
    before = termios.tcgetattr(slave)
    try:
        with Keyboard() as kb:
            assert kb.active
            assert not termios.tcgetattr(slave)[3] & termios.ICANON     # cbreak: no Enter needed
            os.write(master, b"szxq?")
            got = []
            deadline = time.monotonic() + 2.0
            while len(got) < 4 and time.monotonic() < deadline:
                try:
                    got.append(kb.queue.get(timeout=0.1))
                except Exception:  # noqa: BLE001 - queue.Empty
                    pass
            assert got == ["trial_start", "rezero", "trial_stop", "quit"]
        assert termios.tcgetattr(slave) == before
    finally:
        os.close(master)
        tty_in.close()


def test_without_a_terminal_the_keyboard_is_off(monkeypatch):
    r, w = os.pipe()
    monkeypatch.setattr(sys, "stdin", os.fdopen(r, "r"))
    with Keyboard() as kb:
        assert not kb.active
    os.close(w)
