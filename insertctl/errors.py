"""Errors that map to exit codes: 2 for invalid input, 1 for a failed run."""

from __future__ import annotations


class InvalidInput(Exception):
    """Bad recipe, object file or option. Carries one `where: message` line per problem."""

    exit_code = 2

    def __init__(self, problems: list[str]) -> None:
        super().__init__("\n".join(problems))
        self.problems = problems


class RunFailure(Exception):
    exit_code = 1
