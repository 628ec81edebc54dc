"""uatm-assistant: a controlled-English assistant between a vertiport manager and UATM.

The pipeline, one package per stage, each importing only those before it
(docs/architecture.md): ``core`` (errors, limits, the data loader), ``language``
(text to clauses), ``world`` (scenario, facts, the reasoner), ``explain``
(justifications from the reasoning), ``dialogue`` (the session with a manager),
``audit`` (journal and reports) and ``interfaces`` (the command, the chat,
transcripts).
"""

__version__ = "0.1.0"
