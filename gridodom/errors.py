"""The project's exception hierarchy.

Every error that bad input can cause derives from ``GridodomError`` and from
``ValueError``, so callers can catch either; the message says what was wrong
and where (field, index, file, line).
"""


class GridodomError(Exception):
    """Base of every error gridodom raises on purpose."""


class ValidationError(GridodomError, ValueError):
    """An array or value does not have the shape, type or range it must have."""


class DataFormatError(GridodomError, ValueError):
    """A file is truncated, foreign, corrupt or of an unknown format version."""


class ConfigError(GridodomError, ValueError):
    """A configuration file or ``--set`` override is invalid."""


class CheckpointError(GridodomError, ValueError):
    """A checkpoint is unreadable or was made for a different model or grid."""
