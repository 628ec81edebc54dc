"""Explanations that share a shape: agents whose explanations differ only in their number.

An order's justification is one graph of the steps of all its reroutes
(``Explanation.to_json``: dicts, as the journal keeps them).  Each rerouted
agent's part of it (``placed``: the steps its ``rerouted`` atom rests on) is
compared with the others' by what it says but the agent's own number and where
its given facts come from: every step's atom, English, rule and other sources,
cut where the agent's number stands alone (``cut``: not inside a longer
number), and the premises of every step.  Agents with equal parts form a
group (``shape_groups``): the explanation of any of them is the first one's
with the number written in place of the first one's wherever it stands alone
and its own sources of given facts, step for step.  The journal writes each
group's first agent's part once with the list of the others
(``assistant.audit.journal.decision_record``); the audit reports render a group once
(``assistant.audit.model``).  This module reads plain data only.
"""

from __future__ import annotations

from typing import Any

#: Joins a step's strings in a shape key (no journaled text holds it).
_SEP = "\x00"


def placed(steps: list[dict[str, Any]], roots: list[int]) -> list[int]:
    """The ids of the journaled steps that ``roots`` rest on, premises first in
    their order (as ``Explainer`` numbers them)."""
    order: list[int] = []
    seen: set[int] = set()
    for root in roots:
        if root in seen:
            continue
        seen.add(root)
        todo = [(root, iter(steps[root - 1]["premises"]))]
        while todo:
            i, rest = todo[-1]
            for p in rest:
                if p not in seen:
                    seen.add(p)
                    todo.append((p, iter(steps[p - 1]["premises"])))
                    break
            else:
                todo.pop()
                order.append(i)
    return order


_DIGITS = frozenset("0123456789")


def cut(text: str, agent: int) -> tuple[str, ...]:
    """``text`` cut where the agent's number stands alone (not inside a longer
    number): the pieces around it (``assistant.audit.model.renamed`` finds the same places)."""
    word = str(agent)
    pieces = text.split(word)
    if len(pieces) == 1:
        return (text,)
    out = [pieces[0]]
    last = len(pieces) - 1
    for k in range(1, len(pieces)):
        before, after = out[-1], pieces[k]
        digit_before = before[-1] in _DIGITS if before else len(out) > 1
        digit_after = after[0] in _DIGITS if after else k < last
        if digit_before or digit_after:
            out[-1] = before + word + after
        else:
            out.append(after)
    return tuple(out)


def shape_groups(
    steps: list[dict[str, Any]], order: int, agents_rerouted: list[int]
) -> tuple[dict[str, tuple[int, list[int]]], list[dict[str, Any]]]:
    """Each rerouted agent's part of the order's journaled graph (``steps``: the
    dicts of ``Explanation.to_json``), grouped by shape: the first agent of each group, its root in the graph and
    its part (``placed``); and the groups (``first``; ``agents``: the first one and then the
    others, in the order of the reroutes; ``sources``: for each other agent, the
    sources of its given facts, as ``sources`` gives them)."""
    index = {s["atom"]: s["id"] for s in steps if s["holds"]}
    firsts: dict[str, tuple[int, list[int]]] = {}
    groups: dict[tuple[Any, ...], dict[str, Any]] = {}
    for a in agents_rerouted:
        root = index.get(f"rerouted({order},{a})")
        if root is None:
            continue
        order_of = placed(steps, [root])
        ids = {old: new for new, old in enumerate(order_of, start=1)}
        words: list[str] = []
        structure = []
        given: list[str] = []
        for i in order_of:
            s = steps[i - 1]
            source = str(s.get("source") or "")
            leaf, holds = bool(s.get("leaf")), bool(s["holds"])
            if leaf and holds:
                given.append(source)
                source = ""
            rule = s.get("rule")
            words += (s["atom"], s["text"], source, rule or "")
            structure.append(
                (
                    holds,
                    tuple(ids.get(p, 0) for p in s.get("premises", ())),
                    bool(s.get("hidden")),
                    leaf,
                    rule is None,
                )
            )
        key = (cut(_SEP.join(words), a), tuple(structure))
        group = groups.get(key)
        if group is None:
            groups[key] = {"first": a, "agents": [a], "sources": {}}
            firsts[str(a)] = (root, order_of)
        else:
            group["agents"].append(a)
            group["sources"][str(a)] = given
    return firsts, list(groups.values())


__all__ = ["cut", "placed", "shape_groups"]
