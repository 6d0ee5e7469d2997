"""The error hierarchy: every error a user can cause is a ``UrblcError``.

The CLI prints ``str(err)`` as one line and exits non-zero; nothing else reaches the user.
"""

from __future__ import annotations

from pathlib import Path


class UrblcError(Exception):
    """Root of all errors that are the user's input, not a bug."""


class SpecError(UrblcError):
    """A vehicle overlay, profile or URDF is malformed.

    Carries the file, the dotted key and the line so that the message reads
    ``file:line: key: what was expected``.
    """

    def __init__(
        self, path: Path | str | None, key: str | None, message: str, line: int | None = None
    ) -> None:
        self.path = Path(path) if path is not None else None
        self.key = key
        self.line = line
        self.message = message
        where = str(self.path) if self.path is not None else "<input>"
        if line is not None:
            where += f":{line}"
        text = f"{where}: {key}: {message}" if key else f"{where}: {message}"
        super().__init__(text)


class ArtifactError(UrblcError):
    """A build artifact cannot be read (wrong file, other version, corrupted)."""


class SimulationError(UrblcError):
    """The simulation cannot proceed (diverged, bad options)."""


class ProtocolError(UrblcError):
    """A frame on a control link is malformed, oversized or of an unknown kind."""

    def __init__(self, message: str, offset: int | None = None) -> None:
        self.offset = offset
        super().__init__(message if offset is None else f"byte {offset}: {message}")


class BagError(UrblcError):
    """A ROS bag cannot be replayed: not found, unreadable, no such topic, bad messages."""
