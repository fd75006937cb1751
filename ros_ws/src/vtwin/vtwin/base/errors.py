"""Exceptions raised by the core for bad user input.

They carry a message meant for the user (what is wrong and how to fix it);
the CLI prints it without a traceback.
"""


class VtwinError(Exception):
    """Base class of user-facing errors."""


class VesselFileError(VtwinError):
    """A vessel file is malformed.  ``path`` is the offending key path."""

    def __init__(self, source, path, message):
        self.source = str(source)
        self.path = path
        super().__init__(f"{self.source}: {path}: {message}")


class HydroDatabaseError(VtwinError):
    """A hydrodynamic database is missing, stale or malformed."""


class RadiationFitError(VtwinError):
    """A state-space fit of the radiation memory is unstable, non-passive or too inaccurate."""


class TimeDomainError(VtwinError):
    """A time-domain run cannot be set up as asked (time step, free DOFs, options)."""


class WaveRecordError(VtwinError):
    """A measured wave record cannot drive the twin (gaps, NaNs, too short, bad sampling)."""


class RecordingError(VtwinError):
    """A recording is malformed or does not follow the recording/1 topic schema."""
