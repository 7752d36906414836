"""Errors of batch experiments: each names the file (and the key) it is about."""

from __future__ import annotations


class BatchError(ValueError):
    """A batch file is malformed, or a batch cannot run: names the file and the key."""

    def __init__(self, message: str, *, path: str | None = None, key: str | None = None):
        self.path, self.key = path, key
        where = f"{path}: " if path else ""
        what = f"{key}: " if key else ""
        super().__init__(f"{where}{what}{message}")


class StoreError(RuntimeError):
    """A results store is corrupt, not a results store, or in use: never overwritten."""

    def __init__(self, message: str, *, path: str | None = None):
        self.path = path
        super().__init__(f"{path}: {message}" if path else message)
