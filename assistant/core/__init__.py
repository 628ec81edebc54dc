"""Stage 0, what every stage may use: errors (``InputError``, ``ScenarioError``), the
bounds of what is read (``limits``), the loader of ``grammar/`` and ``encodings/``
(``resources``), clingo values as plain data (``values``) and text made safe to
print (``text``). It imports no other stage.
"""
