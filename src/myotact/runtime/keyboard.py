"""Experimenter commands from the keyboard of the terminal running ``myotact run``.

Single keys, no Enter needed (the terminal is put in cbreak mode while the loop runs and restored
after): ``s`` trial start, ``x`` trial stop, ``z`` re-zero, ``q`` quit. Only when stdin is a
terminal; otherwise (scripts, tests) commands come from the marker inlet ``[lsl] commands``.
"""
from __future__ import annotations

import os
import queue
import sys
import threading

__all__ = ["KEYS", "Keyboard"]

KEYS = {"s": "trial_start", "x": "trial_stop", "z": "rezero", "q": "quit"}


class Keyboard:
    """Context manager; ``queue`` receives command strings while it is active."""

    def __init__(self) -> None:
        self.queue: "queue.SimpleQueue[str]" = queue.SimpleQueue()
        self.active = False
        self._saved = None

    def __enter__(self) -> "Keyboard":
        stdin = sys.stdin
        if stdin is None or not stdin.isatty():
            return self
        try:
            import termios
            import tty
        except ImportError:  # pragma: no cover - not POSIX
            return self
        fd = stdin.fileno()
        self._saved = (fd, termios.tcgetattr(fd))
        tty.setcbreak(fd)
        self.active = True
        threading.Thread(target=self._read, args=(fd,), daemon=True,
                         name="myotact-keyboard").start()
        return self

    def _read(self, fd: int) -> None:
        while self.active:
            try:
                ch = os.read(fd, 1).decode("utf-8", "ignore").lower()
            except OSError:
                return
            if ch in KEYS:
                self.queue.put(KEYS[ch])

    def __exit__(self, *exc: object) -> None:
        self.active = False
        if self._saved is not None:
            import termios
            fd, attrs = self._saved
            termios.tcsetattr(fd, termios.TCSADRAIN, attrs)
            self._saved = None
