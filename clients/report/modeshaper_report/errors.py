"""The one error type the report tool raises for bad input: it names the file and the field."""


class ReportError(Exception):
    """A result or job the report cannot render, with where and why.

    ``source`` is the file (or "<result>"), ``path`` a JSON pointer into it, ``message`` the rule
    that was broken. ``str(e)`` is the one line the CLI prints.
    """

    def __init__(self, message, path="", source=""):
        super().__init__(message)
        self.message = message
        self.path = path
        self.source = source

    def __str__(self):
        where = self.source or "<input>"
        if self.path:
            where += " at " + self.path
        return f"{where}: {self.message}"
