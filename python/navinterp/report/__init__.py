"""Results people can look at: one self-contained interactive HTML report of a Solution
(`write_report`) and PNG figures for papers (`write_figures`)."""

from .html import write_report

__all__ = ["write_report"]
