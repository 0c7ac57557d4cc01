"""The verification report: claims with verdicts, figures, Markdown and JSON."""

from assc_verify.claims.core import CONFIRMED, NOT_CHECKABLE, REFUTED, VERDICTS, Claim
from assc_verify.report.common import ReportOptions, ReportSummary
from assc_verify.report.document import write_report

__all__ = [
    "CONFIRMED",
    "Claim",
    "NOT_CHECKABLE",
    "REFUTED",
    "ReportOptions",
    "ReportSummary",
    "VERDICTS",
    "write_report",
]
