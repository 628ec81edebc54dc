"""Stage 6, what a person uses: the ``uatm`` command (``cli``), the chat
(``repl``), transcripts (``transcript``) and the console rendering (``render``).
The only stage that renders with rich.
"""
