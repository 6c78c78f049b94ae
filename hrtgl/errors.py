"""Errors that the CLI reports as one line (exit status 2) instead of a traceback."""


class HrtglError(Exception):
    """A user-facing error: bad input, an impossible parameter, a missing file."""


class GLStageError(HrtglError):
    """An OpenGL error detected right after a named pipeline stage."""

    def __init__(self, stage: str, error: str):
        super().__init__(f"OpenGL error {error} after stage '{stage}'")
        self.stage = stage
        self.error = error
