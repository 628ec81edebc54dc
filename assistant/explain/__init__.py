"""Stage 3, explanations: the supports of an atom from the encodings' rules and
the answer set (``match``), explanation trees in English (``explainer``),
symmetric agents (``symmetry``) and explanations grouped by shape (``shapes``).
Imports the stages before it.
"""
