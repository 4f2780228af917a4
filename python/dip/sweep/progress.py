"""Progress of a sweep: the ``progress=`` callback and/or a tqdm bar."""

from __future__ import annotations

import sys
from typing import Any, Callable, Union

#: ``progress`` callbacks get ``(done, total)`` and may return False to stop.
Progress = Union[None, bool, Callable[[int, int], Any]]


class _Reporter:
    """The progress callback and/or a tqdm bar."""

    def __init__(self, progress: Progress, total: int, desc: str = "dip sweep"):
        self.callback: Callable[[int, int], Any] | None = None
        self.bar = None
        self.done = 0
        self.total = total
        if progress is None or progress is True:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                if progress is True:
                    raise ImportError(
                        "progress=True needs tqdm: pip install tqdm "
                        '(or pip install ".[progress]" from the source tree)'
                    ) from None
                tqdm = None
            if tqdm is not None and (progress is True or _stderr_is_tty()):
                self.bar = tqdm(total=total, desc=desc, unit="run", file=sys.stderr)
        elif callable(progress):
            self.callback = progress
        elif progress is not False:
            raise TypeError(
                "progress must be None (a bar when possible), True, False or a callable "
                f"(done, total) -> bool | None, not {progress!r}"
            )

    def update(self, n: int) -> bool:
        """Counts ``n`` more runs done; False if the callback asked to stop."""
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
        if self.callback is not None:
            return self.callback(self.done, self.total) is not False
        return True

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _stderr_is_tty() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False
