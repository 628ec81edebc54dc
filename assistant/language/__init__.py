"""Stage 1, the manager's language: the clauses a sentence means (``clauses``,
frozen dataclasses), the grammar's parser, errors and suggestions (``parse``),
completion (``complete``) and English phrasing (``english``). Imports only ``core``.
"""
