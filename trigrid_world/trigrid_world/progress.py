"""The progress line of a run."""

from __future__ import annotations

import sys
import time


class ProgressLine:
    """One status line on stderr: redrawn on a terminal, every few seconds in a log."""

    def __init__(self, quiet: bool = False) -> None:
        self.quiet = quiet
        self.tty = sys.stderr.isatty()
        self._last = 0.0
        self._shown = False

    def show(self, p: dict) -> None:
        """Show World.progress() (or the JSON line a world process prints of it)."""
        self.update(int(p["step"]), int(p["stage2"]), int(p["robots"]), float(p["coverage"]))

    def update(self, step: int, stage2: int, robots: int, coverage: float) -> None:
        if self.quiet:
            return
        now = time.monotonic()
        if now - self._last < (0.1 if self.tty else 5.0):
            return
        self._last = now
        stage = "consensus" if stage2 < robots else "search"
        text = (f"step {step:5d} | {stage:9s} | stage 2: {stage2}/{robots} robots | "
                f"coverage {100 * coverage:5.1f}%")
        if self.tty:
            sys.stderr.write("\r" + text)
            self._shown = True
        else:
            sys.stderr.write(text + "\n")
        sys.stderr.flush()

    def close(self) -> None:
        if self._shown:
            sys.stderr.write("\n")
            sys.stderr.flush()
