"""Progress of long computations: a callback protocol and a terminal bar.

The long analysis functions (:func:`reactionboom.tuning.tune_loops`, :func:`~reactionboom.tuning.tune_gimbal_loop`,
:func:`~reactionboom.tuning.tune_wheel_loop`, :func:`reactionboom.response.nonlinear_response`,
:func:`reactionboom.convergence.convergence_table`, :func:`reactionboom.locus.root_locus`) take a keyword-only
``progress`` callable, called as ``progress(done, total, what)``: ``done`` rises monotonically to ``total``
(the last call has ``done == total``), ``what`` names the work (``"tune gimbal loop"``, ...).  The default
``None`` is silent.  The callback only observes: results are the same with and without it.

:class:`ProgressBar` is such a callable that draws a one-line bar with the elapsed time and an estimate of
what remains on a terminal's stderr; :func:`terminal_progress` gives one only when stderr is a terminal
(and not ``quiet``), ``None`` otherwise, so piped and captured output never carries it.

Pure Python (no dependency): importing it costs nothing.

Examples
--------
>>> calls = []
>>> def progress(done, total, what):
...     calls.append((done, total))
>>> notify(progress, 1, 4, "work"); notify(None, 2, 4, "work")
>>> calls
[(1, 4)]
"""

from __future__ import annotations

import sys
import time
from typing import Protocol, TextIO


class Progress(Protocol):
    """What a ``progress=`` argument is called as: ``progress(done, total, what)``."""

    def __call__(self, done: float, total: float, what: str) -> None: ...


def notify(progress: Progress | None, done: float, total: float, what: str) -> None:
    """Call ``progress(done, total, what)`` unless ``progress`` is ``None``."""
    if progress is not None:
        progress(done, total, what)


def format_duration(seconds: float) -> str:
    """``m:ss`` (or ``h:mm:ss`` from an hour), rounded to whole seconds."""
    s = max(0, round(seconds))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class ProgressBar:
    """A terminal progress bar: ``what [#####.....]  50%  0:12 elapsed, ~0:12 left``, redrawn in place.

    Parameters
    ----------
    stream : file, optional
        Where to draw (default: ``sys.stderr`` at each call, so a redirected stderr is honoured).
    width : int
        Characters of the bar itself.
    interval : float
        Least time between two redraws (s); the first and the last call of a task always draw.
    clock : callable
        The time source (s), ``time.monotonic``.

    The estimate of what remains is linear in ``done``: ``elapsed * (total - done) / done`` since the
    task (``what``) began; a new ``what`` starts a new line.  :meth:`close` ends an unfinished line.
    """

    def __init__(self, stream: TextIO | None = None, *, width: int = 30, interval: float = 0.1,
                 clock=time.monotonic):
        self._stream = stream
        self.width = width
        self.interval = interval
        self._clock = clock
        self._what: str | None = None
        self._start = 0.0
        self._last_draw = -float("inf")
        self._open = False  # a drawn line not yet ended by a newline

    @property
    def stream(self) -> TextIO:
        return sys.stderr if self._stream is None else self._stream

    def __repr__(self) -> str:
        return f"<ProgressBar {self._what or 'idle'}>"

    def __call__(self, done: float, total: float, what: str) -> None:
        now = self._clock()
        if what != self._what:
            self._end_line()
            self._what, self._start, self._last_draw = what, now, -float("inf")
        finished = total > 0 and done >= total
        if not finished and now - self._last_draw < self.interval:
            return
        self._last_draw = now
        self.stream.write("\r" + self.line(done, total, now - self._start) + ("\n" if finished else ""))
        self.stream.flush()
        self._open = not finished

    def line(self, done: float, total: float, elapsed: float) -> str:
        """The text of the bar at ``done`` of ``total`` after ``elapsed`` seconds."""
        frac = min(max(done / total, 0.0), 1.0) if total > 0 else 0.0
        filled = int(frac * self.width)
        bar = "#" * filled + "." * (self.width - filled)
        if frac >= 1.0:
            eta = "done"
        elif frac > 0.0:
            eta = f"~{format_duration(elapsed * (1.0 - frac) / frac)} left"
        else:
            eta = "estimating"
        return f"{self._what} [{bar}] {100 * frac:3.0f}%  {format_duration(elapsed)} elapsed, {eta}"

    def _end_line(self) -> None:
        if self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = False

    def close(self) -> None:
        """End an unfinished bar's line (so what follows starts on its own line)."""
        self._end_line()


def terminal_progress(*, quiet: bool = False) -> ProgressBar | None:
    """A :class:`ProgressBar` on stderr when stderr is a terminal and not ``quiet``; ``None`` otherwise."""
    if quiet:
        return None
    isatty = getattr(sys.stderr, "isatty", None)
    try:
        tty = bool(isatty()) if isatty is not None else False
    except (OSError, ValueError):  # a closed or detached stream
        tty = False
    return ProgressBar() if tty else None


__all__ = ["Progress", "ProgressBar", "format_duration", "notify", "terminal_progress"]
