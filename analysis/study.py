"""A study of the pipeline: what it computes, what it needs, and how the report shows it.

Each analysis module exposes ``STUDIES``, a list of :class:`Study` records; ``python -m
analysis`` runs them in order. A study's ``run`` returns its entry for ``summary.json``
(computation only); its ``report`` turns that entry (and the entries of the studies it needs)
into Markdown lines, a pure function of the summary; verdicts are computed there from
numbers, never typed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["Study"]


@dataclass(frozen=True)
class Study:
    """One study of the pipeline.

    Attributes
    ----------
    name : str
        Key in ``summary.json`` and ``--only``.
    title : str
        Section title in the report (with the paper figure or section it reproduces).
    run : callable
        ``(ctx) -> entry``: computes, saves figures, returns a JSON-ready entry; the
        pipeline runs it through :meth:`~analysis.context.Context.entry`, which adds the
        region-2 ``flags`` of every state it rests on (its runs, and the steady states it
        names with ``ctx.rests_on...``).
    needs : tuple of str
        Studies whose entries ``run`` reads; ``--only`` runs them first when missing.
    report : callable or None
        ``(studies: mapping name -> entry, meta) -> list of Markdown lines``; None: no
        section of its own.
    full : bool
        Runs only with ``--full`` (long studies).
    group : str
        Where ``summary.json`` keeps the entry: ``"studies"`` (the paper's) or ``"beyond"``
        (studies that go past the paper: wind, sensors, degradation, energy, sweeps).
    """

    name: str
    title: str
    run: Callable[[Any], dict]
    needs: tuple[str, ...] = ()
    report: Callable[[Mapping[str, dict], Mapping[str, Any]], list[str]] | None = None
    full: bool = False
    group: str = "studies"

    @property
    def summary_line(self) -> str:
        """The first line of the run function's docstring (for ``--list``)."""
        return (self.run.__doc__ or self.title).strip().splitlines()[0]
