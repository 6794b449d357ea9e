"""Every exception glare raises on purpose.

``InputError`` means the user's data is wrong and the message says how to fix it.
"No plan exists" is not an exception: a blocked assembly is a :class:`~glare.model.Plan`
with ``success=False`` and its ``unremoved`` report.
"""

__all__ = [
    "GlareError",
    "InputError",
    "MissingPathError",
    "UnsupportedFormatError",
    "CorruptCadError",
    "EmptyAssemblyError",
    "InvalidMeshError",
    "DuplicatePartError",
    "UnknownPartError",
    "RelationsFileError",
    "PlanFileError",
    "TaskFileError",
    "ConfigError",
    "CheckpointError",
    "MissingDependencyError",
    "EditConflictError",
    "GenerationError",
    "WorkerError",
]


class GlareError(Exception):
    """Root of every error glare raises on purpose."""


class InputError(GlareError, ValueError):
    """The user's data is wrong; the message says what and how to fix it."""


class MissingPathError(InputError, FileNotFoundError):
    """A file or folder that was named does not exist."""


class UnsupportedFormatError(InputError):
    """The path has an extension or layout no reader understands."""


class CorruptCadError(InputError):
    """A CAD file could not be parsed (truncated, corrupt, or not what its extension says)."""


class EmptyAssemblyError(InputError):
    """The input holds no parts (no solids, an empty folder, no triangles)."""


class InvalidMeshError(InputError):
    """A mesh has NaN/inf coordinates, no triangles, or bad indices."""


class DuplicatePartError(InputError):
    """Two parts share one name."""


class UnknownPartError(InputError, KeyError):
    """A name refers to no part of the assembly."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class RelationsFileError(InputError):
    """A ``glare.relations/1`` file is malformed or inconsistent with the assembly."""


class PlanFileError(InputError):
    """A ``glare.plan`` file is malformed or inconsistent with the assembly."""


class TaskFileError(InputError):
    """A ``glare.task`` file is malformed or inconsistent with the assembly."""


class ConfigError(InputError):
    """A configuration file (robot TOML, ...) is malformed."""


class CheckpointError(InputError):
    """A model checkpoint is missing, corrupt, or of another architecture."""


class MissingDependencyError(GlareError, ImportError):
    """An optional dependency is not installed; the message names the extra to install."""


class EditConflictError(GlareError):
    """An edit or save was based on an older version of a file that changed since (another tab
    or program); nothing was written, and the message says how to get the current version."""


class GenerationError(GlareError):
    """The assembly generator could not make a design that passes its self-check."""


class WorkerError(GlareError):
    """A worker process of a parallel stage died (killed for memory, crashed in native code);
    the message names the stage and says to retry with fewer workers."""
