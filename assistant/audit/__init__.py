"""Stage 5, what was said and decided, kept and read back: the journal
(``journal``), the journal model an audit reads (``model``), its Markdown and
HTML reports (``report_md``, ``report_html``) and the ``uatm audit`` commands
(``commands``). Imports the stages before it; the reports import the model only.
"""
