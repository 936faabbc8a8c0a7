"""Errors that map to exit codes: 2 for invalid input, 1 for a failed run."""

from __future__ import annotations


class InvalidInput(Exception):
    """Bad recipe, object file or option. Carries one `where: message` line per problem."""

    exit_code = 2

    def __init__(self, problems: list[str]) -> None:
        super().__init__("\n".join(problems))
        self.problems = problems


class RunFailure(Exception):
    """A stage could not finish. `detail` is a traceback from elsewhere (a worker) that
    `--debug` prints."""

    exit_code = 1

    def __init__(self, message: str, detail: str | None = None) -> None:
        super().__init__(message)
        self.detail = detail


class DamagedFile(RunFailure):
    """A file in the run folder that cannot be read back (truncated, empty or garbage)."""

    def __init__(self, path, reason: str, remedy: str) -> None:
        super().__init__(f"{path}: damaged ({reason}); {remedy}")
        self.path, self.reason, self.remedy = path, reason, remedy

    def __reduce__(self):  # from a fit's process back to the stage (insertctl.runner.fits)
        return type(self), (self.path, self.reason, self.remedy)
