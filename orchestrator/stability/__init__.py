"""The hard-case stability suite (``sandstorm stability``): see :mod:`orchestrator.stability.suite`."""

from .cases import CASES, Case, case_by_name
from .suite import CaseResult, format_table, main, run_case, run_suite

__all__ = ["CASES", "Case", "CaseResult", "case_by_name", "format_table", "main", "run_case", "run_suite"]
