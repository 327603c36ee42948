"""What the long-running commands tell a person as they go, and how they hear a person stop
them: a progress bar on stderr, each distinct warning once, and a Ctrl-C that no library can
swallow (no dependency beyond the stdlib)."""
from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
import warnings
from typing import Callable, Iterator, TextIO


class ProgressBar:
    """Report ``done / total`` of a task on a stream.

    Nothing is shown before ``delay`` seconds have passed, so quick tasks stay silent. Then on
    a terminal the bar redraws in place at most every ``interval`` seconds; on a pipe or a log
    file it writes a line at each tenth of the way so that logs stay short.
    """

    def __init__(self, total: float, label: str, stream: TextIO | None = None,
                 interval: float = 0.2, width: int = 30, delay: float = 1.0) -> None:
        self.total, self.label = max(total, 1e-300), label
        self.interval, self.width, self.delay = interval, width, delay
        self.stream = sys.stderr if stream is None else stream
        self.tty = self.stream.isatty()
        self.start = time.perf_counter()
        self._last_draw = -float('inf')
        self._last_tenth = -1

    def update(self, done: float) -> None:
        """Show that ``done`` of ``total`` is finished."""
        fraction = min(max(done / self.total, 0.0), 1.0)
        now = time.perf_counter()
        if now - self.start < self.delay:
            return
        if self.tty:
            if now - self._last_draw >= self.interval or fraction >= 1.0:
                self._last_draw = now
                self.stream.write('\r' + self._text(fraction, now))
                self.stream.flush()
        elif int(fraction * 10) > self._last_tenth:
            self._last_tenth = int(fraction * 10)
            self.stream.write(self._text(fraction, now) + '\n')
            self.stream.flush()

    def close(self) -> None:
        """End the bar's line on a terminal."""
        if self.tty and self._last_draw > -float('inf'):
            self.stream.write('\n')
            self.stream.flush()

    def _text(self, fraction: float, now: float) -> str:
        filled = int(round(fraction * self.width))
        bar = '#' * filled + '-' * (self.width - filled)
        return f'{self.label} [{bar}] {100 * fraction:5.1f}% {now - self.start:6.1f} s'


@contextlib.contextmanager
def said_once(category: type[Warning], say: Callable[[str], None] | None,
              seen: set[str] | None = None) -> Iterator[set[str]]:
    """Within the block, each distinct warning of ``category`` goes to ``say(text)`` once.

    Many cases (a grid's cells, a sweep's cases, a node's reconfigurations) share their
    warnings: a person needs each once, when it first arises. ``say=None`` drops them (a
    candidate configuration that is not applied); ``seen`` carries the texts already said
    from one block to the next. Other warnings are shown as Python would show them.
    """
    said = set() if seen is None else seen
    with warnings.catch_warnings():
        warnings.simplefilter('always', category)
        shown = warnings.showwarning

        def show(message, kind, filename, lineno, file=None, line=None):
            if not issubclass(kind, category):
                return shown(message, kind, filename, lineno, file, line)
            if say is not None and str(message) not in said:
                said.add(str(message))
                say(str(message))
        warnings.showwarning = show
        yield said


class _Interrupts:
    """SIGINT raises KeyboardInterrupt, as Python's own handler does, and is also remembered.

    Python runs a signal's handler wherever the main thread happens to be, and an exception
    raised in a few places there is printed and dropped, never propagated: a gc callback (the
    Dask client registers one), a ``__del__``, a weakref callback. A sweep whose Ctrl-C landed
    in one of those ran on to its end and exited 0. The loops of a long command therefore also
    ask :func:`raise_if_interrupted` between the results they take.
    """

    def __init__(self) -> None:
        self.pending = False

    def __call__(self, signum: int, frame: object) -> None:
        self.pending = True
        raise KeyboardInterrupt


_INTERRUPTS = _Interrupts()


def take_interrupts() -> None:
    """Have SIGINT raise KeyboardInterrupt and be remembered (:func:`raise_if_interrupted`).

    Also where SIGINT came ignored: a command a script starts in the background (``cmd &``
    without job control) inherits it ignored, and ``kill -INT`` would not stop it cleanly.
    A handler a program set of its own is left alone, and only the main thread may set one.
    """
    if threading.current_thread() is not threading.main_thread():
        return
    if signal.getsignal(signal.SIGINT) in (signal.SIG_IGN, signal.SIG_DFL,
                                           signal.default_int_handler, _INTERRUPTS):
        _INTERRUPTS.pending = False
        signal.signal(signal.SIGINT, _INTERRUPTS)


def raise_if_interrupted() -> None:
    """Raise KeyboardInterrupt if a SIGINT came since :func:`take_interrupts` and its own
    KeyboardInterrupt was dropped where it was raised (the flag clears as it raises here)."""
    if _INTERRUPTS.pending:
        _INTERRUPTS.pending = False
        raise KeyboardInterrupt
