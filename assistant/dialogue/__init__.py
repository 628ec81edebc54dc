"""Stage 4, the conversation with a manager: the session (``session``: one
handler per sentence kind, the readback, the orders, time), ``Help`` and
follow-ups (``conversation``) and the reply (``reply``). Imports the stages
before it.
"""
