"""The one error type for bad input: it names the file (or config key), field and problem."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input data or configuration.

    The message reads ``<source>: <field>: <problem>`` so that one line tells the user what to fix.
    """

    def __init__(self, source, field: str, problem: str):
        self.source, self.field, self.problem = str(source), field, problem
        super().__init__(f"{source}: {field}: {problem}")
