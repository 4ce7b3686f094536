"""A progress bar on stderr, shown only for runs longer than a second."""

import sys
import time


class ProgressBar:
    """``bar(done, total)`` redraws ``label [#####.....] done/total``; silent for the first ``delay`` s.

    ``ProgressBar.open_line`` is true while a bar is drawn and not finished (a message after
    an interrupt then starts on a new line).
    """

    open_line = False

    def __init__(self, label="", stream=None, delay=1.0, width=30):
        self.label, self.stream, self.delay, self.width = label, stream or sys.stderr, delay, width
        self.t0 = time.perf_counter()
        self.shown = False

    def __call__(self, done, total, label=None):
        label = self.label if label is None else label
        elapsed = time.perf_counter() - self.t0
        if elapsed < self.delay and not self.shown:
            return
        fill = int(self.width * done / max(total, 1))
        ProgressBar.open_line = done < total       # before writing: "\r" flushes stderr at once
        self.stream.write(f"\r{label} [{'#' * fill}{'.' * (self.width - fill)}] {done}/{total} {elapsed:.0f} s")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()
        self.shown = True
