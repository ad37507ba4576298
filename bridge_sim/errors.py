"""The one error a user sees for bad input: it names the file, the key and the problem."""


class InputError(Exception):
    """Bad input. Printed by the CLI as one line, exit code 2, no traceback."""

    def __init__(self, file, key, problem):
        self.file = str(file) if file is not None else "<input>"
        self.key = key or "<top>"
        self.problem = problem
        super().__init__(f"{self.file}: {self.key}: {problem}")


class SimulationError(Exception):
    """A run that cannot go on (for example a solver fault); names the case and the step."""
