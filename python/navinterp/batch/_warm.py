"""Imported by the local pool's fork server (`multiprocessing` preloads modules by name): its
import runs `job.warm_up`, so that every worker forked from the server starts with navinterp's
estimation, export and report code loaded, and no recording pays for it."""

from .job import warm_up

warm_up()
