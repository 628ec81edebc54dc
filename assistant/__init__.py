"""uatm-assistant: a controlled-English assistant between a vertiport manager and UATM.

The pipeline, one module per stage: ``parse`` (text to ``language`` objects),
``facts`` (meaning to clingo symbols), ``reason`` (clingo over ``encodings/``),
``explain`` (justifications from the reasoning), ``english`` and ``render``
(replies in words and on the console).
"""

__version__ = "0.1.0"
