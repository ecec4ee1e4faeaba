"""modeshaper_report: figures and one HTML page from any modeshaper result.

Entry points: ``modeshaper-report RESULT.json --out DIR [--job JOB.json]`` (the script next to
this package) or ``python3 -m modeshaper_report`` with ``clients/report`` on ``sys.path``.
"""

from modeshaper_report.errors import ReportError

__all__ = ["ReportError"]
