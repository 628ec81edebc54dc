"""The answer set read where it is: in the grounder's symbol table (``Model``).

The encodings are stratified, so the grounder derives the whole answer set as
facts: ``_facts_of`` reads the atoms of one predicate, and ``Model`` the
atoms of every window of a session, only when asked.  Reading symbols through
clingo's Python API costs several calls each; these functions call clingo's C
API directly with buffers made once where its binding is as expected
(``_C_API``), and the Python API where it is not (``_api_facts_of``): the same
atoms, in the same order (``tests/test_reason.py`` compares them).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Collection, Iterable, Iterator, Sequence
from itertools import chain, islice
from typing import Any, TypeVar

import clingo
from clingo import Symbol

from assistant.core.values import natives
from assistant.world.encodings import PROJECTED, Signature

T = TypeVar("T")


class Model:
    """The answer set of the session's controls, read where it is.

    Every part of the encodings is stratified over the parts grounded before it,
    so the grounder derives the whole answer set as facts: membership is a
    look-up in the grounder's symbol table and the atoms of one predicate are
    read only when asked for. No Python work is spent on predicates nobody reads.
    The view is live: it sees what later ground calls (and windows) add. A
    session's controls are its windows, oldest first; an atom carried into a
    newer window is read once.
    """

    def __init__(self, ctls: clingo.Control | list[clingo.Control]) -> None:
        self._ctls = ctls if isinstance(ctls, list) else [ctls]

    def __contains__(self, atom: object) -> bool:
        if not isinstance(atom, Symbol):
            return False
        for ctl in reversed(self._ctls):  # noqa: SIM110 (a loop: no generator a look-up)
            if _holds(ctl, atom):
                return True
        return False

    @property
    def size(self) -> int:
        """The number of atoms of the controls (a few calls into clingo)."""
        return sum(len(ctl.symbolic_atoms) for ctl in self._ctls)

    @property
    def atoms(self) -> frozenset[Symbol]:
        """Every atom that holds (reads the whole symbol table: for tests and small models)."""
        return self.atoms_but(())

    def atoms_but(self, names: Collection[str]) -> frozenset[Symbol]:
        """Every atom that holds but those of the predicates called ``names``:
        read in one pass over each control's symbol table through clingo's C API
        (``_c_every_handle``), those of ``names`` read by signature and taken
        out; else a signature at a time, as ``of`` reads them."""
        every: set[int] = set()
        for ctl in self._ctls:
            handles = _c_every_handle(ctl)
            if handles is None:
                return self._atoms_by_signature(names)
            every.update(handles)
        for ctl in self._ctls:
            atoms = ctl.symbolic_atoms
            for name, arity, positive in atoms.signatures:
                if name in names or name.startswith(PROJECTED):
                    every.difference_update(
                        a.symbol._rep for a in atoms.by_signature(name, arity, positive)
                    )
        return frozenset(map(Symbol, every))

    def _atoms_by_signature(self, names: Collection[str]) -> frozenset[Symbol]:
        """``atoms_but``, a signature at a time."""
        found: set[Symbol] = set()
        for ctl in self._ctls:
            atoms = ctl.symbolic_atoms
            for name, arity, positive in atoms.signatures:
                if name in names or name.startswith(PROJECTED):
                    continue
                if positive:
                    found.update(_facts_of(ctl, name, arity))
                else:  # classically negated: -p(...)
                    found.update(
                        a.symbol for a in atoms.by_signature(name, arity, False) if a.is_fact
                    )
        return frozenset(found)

    def of(self, name: str, arity: int) -> list[Symbol]:
        """The atoms of ``name/arity``, in the grounder's (deterministic) order."""
        if len(self._ctls) == 1:
            return _facts_of(self._ctls[0], name, arity)
        seen: set[Symbol] = set()
        out: list[Symbol] = []
        for ctl in self._ctls:
            for symbol in _facts_of(ctl, name, arity):
                if symbol not in seen:
                    seen.add(symbol)
                    out.append(symbol)
        return out

    def few(self, name: str, arity: int, most: int) -> list[Symbol] | None:
        """``of(name, arity)`` when it has at most ``most`` atoms, else ``None``
        (reading no more than ``most + 1`` of them from each control)."""
        seen: dict[Symbol, None] = {}
        for ctl in self._ctls:
            found = _facts_of(ctl, name, arity, most + 1)
            seen.update(dict.fromkeys(found))
            if len(found) > most or len(seen) > most:
                return None
        return list(seen)

    def rows(self, name: str, arity: int) -> Iterator[tuple[int, ...]]:
        """The integer arguments of the ``name/arity`` atoms (0 for a non-number),
        read from clingo in bulk."""
        values = natives(self.of(name, arity))
        rows = [value[1:] for value in values if type(value) is tuple]
        if set(map(type, chain.from_iterable(rows))) <= {int}:
            return iter(rows)  # numbers only (the common case): the arguments as they are
        return iter([tuple(v if isinstance(v, int) else 0 for v in row) for row in rows])


def _facts_of(ctl: clingo.Control, name: str, arity: int, most: int | None = None) -> list[Symbol]:
    """The atoms of ``name/arity`` that are facts, in the grounder's order (the
    first ``most`` of them, when given): through clingo's C API directly where
    its binding is as expected (``_c_facts_of``), else through the Python API."""
    global _C_API
    if _C_API:
        try:
            return _c_facts_of(ctl, name, arity, most)
        except (AttributeError, TypeError, ImportError):  # the binding changed: use the API
            _C_API = False
    return _api_facts_of(ctl, name, arity, most)


def _api_facts_of(
    ctl: clingo.Control, name: str, arity: int, most: int | None = None
) -> list[Symbol]:
    facts = (a.symbol for a in ctl.symbolic_atoms.by_signature(name, arity) if a.is_fact)
    return list(facts if most is None else islice(facts, most))


#: Whether ``_facts_of`` goes through clingo's C API (until its binding is not as expected).
_C_API = True


def _c_facts_of(
    ctl: clingo.Control, name: str, arity: int, most: int | None = None
) -> list[Symbol]:
    """``_api_facts_of`` with the C functions the Python API wraps (clingo.h's
    ``clingo_symbolic_atoms_*``), called through clingo's own cffi binding with
    the result buffers made once: the Python API makes an object and a buffer
    per call and per atom, and an order at 10,000 agents reads 60,000 atoms
    (3.6 us each that way, 1.2 us this one; ``tests/test_reason.py`` compares
    the two). A C function that reports an error gives way to the Python API,
    which raises it."""
    found = _c_walk(ctl, (name, arity), most, Symbol)
    return _api_facts_of(ctl, name, arity, most) if found is None else found


def _c_walk(
    ctl: clingo.Control, signature: Signature | None, most: int | None, made: Callable[[int], T]
) -> list[T] | None:
    """The atoms of ``signature`` in ``ctl`` that are facts (of every predicate
    when it is ``None``, in one pass over the symbol table), in the grounder's
    order, the first ``most`` of them when given: ``made`` of each one's symbol
    (clingo's handle of it). ``None`` when a C function reports an error."""
    from clingo._internal import _ffi, _lib  # type: ignore[attr-defined]

    rep = ctl.symbolic_atoms._rep
    it = _ffi.new("clingo_symbolic_atom_iterator_t*")
    valid, fact, symbol = _ffi.new("bool*"), _ffi.new("bool*"), _ffi.new("clingo_symbol_t*")
    sig = _ffi.NULL
    if signature is not None:
        sig = _ffi.new("clingo_signature_t*")
        if not _lib.clingo_signature_create(signature[0].encode(), signature[1], True, sig):
            return None
    if not _lib.clingo_symbolic_atoms_begin(rep, sig, it):
        return None
    is_valid, is_fact = _lib.clingo_symbolic_atoms_is_valid, _lib.clingo_symbolic_atoms_is_fact
    symbol_of, step = _lib.clingo_symbolic_atoms_symbol, _lib.clingo_symbolic_atoms_next
    out: list[T] = []
    at = it[0]
    while most is None or len(out) < most:
        if not is_valid(rep, at, valid):
            return None
        if not valid[0]:
            return out
        if not is_fact(rep, at, fact):
            return None
        if fact[0]:
            if not symbol_of(rep, at, symbol):
                return None
            out.append(made(symbol[0]))
        if not step(rep, at, it):
            return None
        at = it[0]
    return out


def _holds(ctl: clingo.Control, atom: Symbol) -> bool:
    """Whether ``atom`` is a fact of ``ctl``: through clingo's C API (``_c_holds``)
    where its binding is as expected, else through the Python API."""
    global _C_API
    if _C_API:
        try:
            held = _c_holds(ctl, atom)
        except (AttributeError, TypeError, ImportError):  # the binding changed: use the API
            _C_API = False
        else:
            if held is not None:
                return held
    found = ctl.symbolic_atoms[atom]
    return found is not None and found.is_fact


def _c_holds(ctl: clingo.Control, atom: Symbol) -> bool | None:
    """``_holds`` with the C functions the Python API wraps: the API makes a
    symbol table object, an iterator and an atom object a look-up, 11.5 us against
    3 us here with the buffers made once a thread (an explanation looks up each of
    its premises). ``None`` when a C function reports an error (the API then
    raises it)."""
    try:
        table, it, flag, control_atoms, find, is_valid, is_fact = _LOCAL.holds
    except AttributeError:
        from clingo._internal import _ffi, _lib  # type: ignore[attr-defined]

        _LOCAL.holds = table, it, flag, control_atoms, find, is_valid, is_fact = (
            _ffi.new("clingo_symbolic_atoms_t**"),
            _ffi.new("clingo_symbolic_atom_iterator_t*"),
            _ffi.new("bool*"),
            _lib.clingo_control_symbolic_atoms,
            _lib.clingo_symbolic_atoms_find,
            _lib.clingo_symbolic_atoms_is_valid,
            _lib.clingo_symbolic_atoms_is_fact,
        )
    if not control_atoms(ctl._rep, table):
        return None
    rep = table[0]
    if not (find(rep, atom._rep, it) and is_valid(rep, it[0], flag)):
        return None
    if not flag[0]:
        return False
    if not is_fact(rep, it[0], flag):
        return None
    return bool(flag[0])


#: Buffers of ``_c_holds``, one set a thread.
_LOCAL = threading.local()


def _with_atoms(ctl: clingo.Control, signatures: Iterable[Signature]) -> set[Signature]:
    """Those of ``signatures`` that ``ctl`` has an atom of (a fact or not): through
    the C functions ``_c_walk`` calls, with the buffers made once, else through
    the API (a step asks about some twenty predicates: ``Reasoner._step_parts``
    takes 0.09 ms a call this way, 0.18 ms through the API)."""
    global _C_API
    asked = list(signatures)
    if _C_API and asked:
        try:
            from clingo._internal import _ffi, _lib  # type: ignore[attr-defined]

            rep = ctl.symbolic_atoms._rep
            sig = _ffi.new("clingo_signature_t*")
            it = _ffi.new("clingo_symbolic_atom_iterator_t*")
            valid = _ffi.new("bool*")
            found: set[Signature] = set()
            for name, arity in asked:
                if not (
                    _lib.clingo_signature_create(name.encode(), arity, True, sig)
                    and _lib.clingo_symbolic_atoms_begin(rep, sig, it)
                    and _lib.clingo_symbolic_atoms_is_valid(rep, it[0], valid)
                ):
                    raise TypeError("clingo_symbolic_atoms_begin")
                if valid[0]:
                    found.add((name, arity))
            return found
        except (AttributeError, TypeError, ImportError):
            _C_API = False
    return {
        (name, arity)
        for name, arity in asked
        if next(iter(ctl.symbolic_atoms.by_signature(name, arity)), None) is not None
    }


def _c_every_handle(ctl: clingo.Control) -> list[int] | None:
    """The atoms of ``ctl`` that are facts, as clingo's handles of their symbols
    (equal symbols have equal handles), in one pass over the whole symbol table
    (``_c_walk``): about a quarter of the time of reading it a signature at a
    time. ``None`` when the C API is off or reports an error (then ``_C_API``
    is off)."""
    global _C_API
    if not _C_API:
        return None
    try:
        found = _c_walk(ctl, None, None, int)
    except (AttributeError, TypeError, ImportError):
        found = None
    if found is None:
        _C_API = False
    return found


def _every_fact(ctl: clingo.Control) -> list[Symbol] | None:
    """Every atom of ``ctl``, predicate by predicate in the grounder's order
    (``_facts_of``); ``None`` when one is not a fact."""
    atoms = ctl.symbolic_atoms
    found: list[Symbol] = []
    for name, arity, positive in atoms.signatures:
        if positive:
            found.extend(_facts_of(ctl, name, arity))
        else:  # classically negated: -p(...)
            found.extend(a.symbol for a in atoms.by_signature(name, arity, False) if a.is_fact)
    return found if len(found) == len(atoms) else None


def _symbol_array(symbols: Sequence[Symbol]) -> Any | None:
    """``symbols`` as a C array of clingo symbols, for ``_c_add_facts``; ``None``
    when the C API is off or its binding is not as expected."""
    if not (_C_API and symbols):
        return None
    try:
        from clingo._internal import _ffi  # type: ignore[attr-defined]

        return _ffi.new("clingo_symbol_t[]", [symbol._rep for symbol in symbols])
    except (AttributeError, TypeError, ImportError):
        return None


def _c_add_facts(ctl: clingo.Control, symbols: Any, count: int) -> bool:
    """Give ``ctl`` the ``count`` symbols of the C array ``symbols`` as facts,
    through clingo's C API (a rule and an atom an atom, as ``Backend`` does, at a
    third of its cost); ``False`` when the binding is not as expected (then
    ``_C_API`` is off)."""
    global _C_API
    if not _C_API:
        return False
    try:
        from clingo._internal import _ffi, _lib  # type: ignore[attr-defined]

        with ctl.backend() as backend:
            rep = backend._rep
            atom = _ffi.new("clingo_atom_t*")
            add, rule, none = _lib.clingo_backend_add_atom, _lib.clingo_backend_rule, _ffi.NULL
            for i in range(count):
                if not (add(rep, symbols + i, atom) and rule(rep, False, atom, 1, none, 0)):
                    _C_API = False
                    return False
    except (AttributeError, TypeError, ImportError):
        _C_API = False
        return False
    return True


def _add_facts(ctl: clingo.Control, symbols: Sequence[Symbol]) -> None:
    """Give ``ctl`` the ``symbols`` as facts: through clingo's C API
    (``_c_add_facts``) where its binding is as expected, else through ``Backend``."""
    array = _symbol_array(symbols)
    if array is not None and _c_add_facts(ctl, array, len(symbols)):
        return
    with ctl.backend() as backend:  # (a fact given twice is the same fact)
        for symbol in symbols:
            backend.add_rule([backend.add_atom(symbol)])
