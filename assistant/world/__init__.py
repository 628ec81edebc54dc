"""Stage 2, the world the sentences are about: a scenario read and checked
(``scenario``), clauses as clingo facts (``facts``), the encodings' rules
(``rules``), the multi-shot reasoner and its windows (``reason``), routes
(``routes``), messages over time (``timeline``) and generated scenarios
(``generate``). Imports ``core`` and ``language``.
"""
