"""Typed, path-tracking access to result and job JSON.

Every accessor either returns a value of the promised shape or raises ReportError naming the
JSON pointer and what was expected, so a malformed result never surfaces as a traceback.
Conventions read here (docs/contributing.md): complex numbers are ``[re, im]``, matrices are
``{"rows", "cols", "data": [row-major]}``.
"""

import math

import numpy as np

from modeshaper_report.errors import ReportError

_MISSING = object()


def _describe(value):
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value[:40]!r}"
    if isinstance(value, list):
        return f"an array of {len(value)}"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


class Node:
    """One JSON value and where it sits (``source`` file, JSON pointer ``path``)."""

    def __init__(self, value, path="", source=""):
        self.value = value
        self.path = path
        self.source = source

    def fail(self, message):
        raise ReportError(message, self.path or "/", self.source)

    def _expect(self, what):
        self.fail(f"expected {what}, got {_describe(self.value)}")

    # --- navigation -------------------------------------------------------------------------
    def has(self, key):
        return isinstance(self.value, dict) and key in self.value and self.value[key] is not None

    def at(self, key):
        if isinstance(key, int):
            if not isinstance(self.value, list):
                self._expect("an array")
            if not 0 <= key < len(self.value):
                self.fail(f"has {len(self.value)} entries, needs entry {key}")
            return Node(self.value[key], f"{self.path}/{key}", self.source)
        if not isinstance(self.value, dict):
            self._expect("an object")
        if key not in self.value:
            self.fail(f"missing required field '{key}'")
        return Node(self.value[key], f"{self.path}/{key}", self.source)

    def get(self, key):
        """The child, or None when absent or null."""
        return self.at(key) if self.has(key) else None

    def items(self):
        if not isinstance(self.value, list):
            self._expect("an array")
        return [self.at(i) for i in range(len(self.value))]

    def keys(self):
        if not isinstance(self.value, dict):
            self._expect("an object")
        return list(self.value)

    def __len__(self):
        if not isinstance(self.value, (list, dict)):
            self._expect("an array or object")
        return len(self.value)

    # --- scalars ----------------------------------------------------------------------------
    def number(self, key=None, default=_MISSING):
        if key is not None:
            if not self.has(key):
                if default is _MISSING:
                    self.at(key)
                return default
            return self.at(key).number()
        if not _is_number(self.value):
            self._expect("a finite number")
        return float(self.value)

    def integer(self, key=None, default=_MISSING):
        if key is not None:
            if not self.has(key):
                if default is _MISSING:
                    self.at(key)
                return default
            return self.at(key).integer()
        if not (_is_number(self.value) and float(self.value).is_integer()):
            self._expect("an integer")
        return int(self.value)

    def string(self, key=None, default=_MISSING):
        if key is not None:
            if not self.has(key):
                if default is _MISSING:
                    self.at(key)
                return default
            return self.at(key).string()
        if not isinstance(self.value, str):
            self._expect("a string")
        return self.value

    def boolean(self, key=None, default=_MISSING):
        if key is not None:
            if not self.has(key):
                if default is _MISSING:
                    self.at(key)
                return default
            return self.at(key).boolean()
        if not isinstance(self.value, bool):
            self._expect("true or false")
        return self.value

    def complex(self):
        v = self.value
        if isinstance(v, list) and len(v) == 2 and all(_is_number(x) for x in v):
            return complex(v[0], v[1])
        if _is_number(v):
            return complex(v, 0.0)
        self._expect("a complex number [re, im]")

    # --- arrays -----------------------------------------------------------------------------
    def vector(self, length=None):
        v = self.value
        if not isinstance(v, list):
            self._expect("an array of numbers")
        for i, x in enumerate(v):
            if not _is_number(x):
                self.at(i)._expect("a finite number")
        if length is not None and len(v) != length:
            self.fail(f"has {len(v)} entries, expected {length}")
        return np.asarray(v, dtype=float)

    def complex_vector(self, length=None):
        items = self.items()
        if length is not None and len(items) != length:
            self.fail(f"has {len(items)} entries, expected {length}")
        return np.array([n.complex() for n in items], dtype=complex)

    def _matrix_shape(self, rows, cols):
        r = self.integer("rows")
        c = self.integer("cols")
        if r < 0 or c < 0:
            self.fail(f"has a negative shape {r} x {c}")
        if rows is not None and r != rows:
            self.at("rows").fail(f"= {r}, expected {rows}")
        if cols is not None and c != cols:
            self.at("cols").fail(f"= {c}, expected {cols}")
        data = self.at("data")
        if not isinstance(data.value, list):
            data._expect("an array (row-major matrix data)")
        if len(data.value) != r * c:
            data.fail(f"has {len(data.value)} entries, rows * cols = {r} * {c} = {r * c}")
        return r, c, data

    def matrix(self, rows=None, cols=None):
        """A real matrix {"rows", "cols", "data"} as an ndarray of shape (rows, cols)."""
        r, c, data = self._matrix_shape(rows, cols)
        return data.vector().reshape(r, c)

    def complex_matrix(self, rows=None, cols=None):
        """A complex matrix whose data entries are [re, im] pairs."""
        r, c, data = self._matrix_shape(rows, cols)
        return data.complex_vector().reshape(r, c)


def envelope(doc, source):
    """The top level of a result file: checks status and returns (kind, result Node, meta).

    A failed job (``status: "error"``) is reported with the engine's own code, message and
    pointer into the job, since there is nothing to plot.
    """
    root = Node(doc, "", source)
    if not isinstance(doc, dict):
        root._expect("a modeshaper result object (with 'kind', 'status', 'result')")
    status = root.string("status")
    if status == "error":
        err = root.get("error")
        code = err.string("code", "unknown") if err else "unknown"
        msg = err.string("message", "(no message)") if err else "(no message)"
        where = err.string("path", "") if err else ""
        raise ReportError(
            f"the job failed ({code}{', at ' + where if where else ''}): {msg}; there is nothing to plot",
            "/status", source)
    if status != "ok":
        root.at("status").fail(f"= {status!r}: expected 'ok' or 'error'")
    kind = root.string("kind")
    meta = {
        "kind": kind,
        "engine_version": root.string("engine_version", "?"),
        "job_hash": root.string("job_hash", "?"),
        "wall_time_s": root.number("wall_time_s", None),
        "seed": root.get("seed").value if root.has("seed") else None,
    }
    return kind, root.at("result"), meta
