"""`Solution` and `Parameter` live in `navinterp.solution`, beside the data model; this module
keeps their old import path."""

from ..solution import Parameter, Solution

__all__ = ["Parameter", "Solution"]
