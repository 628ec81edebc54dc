"""Loading and checking a scenario: an ASP file in the paper's vocabulary.

``load_scenario`` reads the file, lets clingo's parser decide what every statement
is (only facts and rules over ``VOCABULARY`` pass), grounds and solves the
scenario alone (it must have exactly one model, within a time budget), runs
``encodings/check.lp`` over that model and refuses the scenario, at the offending
fact's file and line, when the check derives an ``err/2``.

Why this path and not clingo alone (``benchmarks/loading.py``, BENCHMARKS.md
"Scenario loading"): from the S to the L tier it loads in 0.66-0.78x the time
clingo takes to ground the file with ``check.lp`` and read the vocabulary in bulk,
although it also checks every statement and keeps the lines explanations cite.
What makes it faster is in two modules, each with its reason: ``reading`` (fact
lines read by a regular expression, not by clingo's parser) and ``model`` (the
atoms of those lines read from them, not from clingo).

The modules, each importing only those above it in this list:

- ``vocabulary``: the predicates a scenario may use; ``Location``, ``FactRows``.
- ``terms``: patterns of the terms of the scenario's rules, matched and evaluated.
- ``statements``: what clingo's parser reads, refused or made a ``_Stmt``.
- ``reading``: the text, fact lines apart (``_FactLines``), the rest parsed.
- ``grounding``: the time budget's two tiers (in this process, or in a child).
- ``sources``: the statement that gives an atom, for explanations.
- ``model``: ``Scenario``, its unique model and its views.
- ``messages``: the English of what ``check.lp`` finds wrong.
- ``loading``: ``load_scenario``, all of the above in order.
"""

from assistant.world.scenario.grounding import DEFAULT_BUDGET
from assistant.world.scenario.loading import load_scenario
from assistant.world.scenario.model import Scenario
from assistant.world.scenario.vocabulary import VOCABULARY, FactRows, Location, Row, Signature

__all__ = [
    "DEFAULT_BUDGET",
    "VOCABULARY",
    "FactRows",
    "Location",
    "Row",
    "Scenario",
    "Signature",
    "load_scenario",
]
