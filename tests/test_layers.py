"""The stages as packages (issue 19): every module of ``assistant/`` imports only
modules of its own stage or of the stages before it, there is no import cycle
(imports inside functions counted too), only the interfaces render with rich,
and the audit reports read the journal model, nothing imports back.

An import under ``if TYPE_CHECKING:`` must follow the stage order too, but it makes
no cycle: it is never run. (The handlers of ``assistant/dialogue`` name the
``Session`` that calls them that way.)

The order: core, language, world, explain, dialogue, audit, interfaces.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
from functools import cache
from pathlib import Path

import pytest

import assistant

ROOT = Path(__file__).resolve().parent.parent
STAGES = ("core", "language", "world", "explain", "dialogue", "audit", "interfaces")


def modules() -> dict[str, Path]:
    """Every module of the package by its dotted name."""
    found = {}
    for path in sorted((ROOT / "assistant").rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        found[name] = path
    return found


def _type_only(tree: ast.Module) -> set[ast.AST]:
    """The import statements under ``if TYPE_CHECKING:``."""
    out: set[ast.AST] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and ast.unparse(node.test) in (
            "TYPE_CHECKING",
            "typing.TYPE_CHECKING",
        ):
            for child in node.body:
                out.update(ast.walk(child))
    return out


@cache
def tree_of(path: Path) -> ast.Module:
    """The module at ``path``, parsed (once a process: the tests only read it)."""
    return ast.parse(path.read_text(encoding="utf-8"))


def imports(name: str, path: Path, typing: bool = True) -> set[str]:
    """The modules of the package that ``name`` imports, anywhere in its code
    (but, without ``typing``, under ``if TYPE_CHECKING:``)."""
    tree = tree_of(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out: set[str] = set()
    known = modules()
    skipped = set() if typing else _type_only(tree)
    for node in ast.walk(tree):
        if node in skipped:
            continue
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        for target in targets:
            if target in known and target != name:
                out.add(target)
    return out


def stage(name: str) -> int:
    """The rank of a module's stage; the package's own ``__init__`` is -1."""
    parts = name.split(".")
    if len(parts) == 1:
        return -1
    assert parts[1] in STAGES, f"{name} is in no stage: {STAGES}"
    return STAGES.index(parts[1])


def test_every_module_is_in_a_stage_and_imports() -> None:
    found = modules()
    assert {n.split(".")[1] for n in found if n.count(".") >= 1} == set(STAGES)
    for info in pkgutil.walk_packages(assistant.__path__, "assistant."):
        importlib.import_module(info.name)
    assert len(found) >= 35


@pytest.mark.parametrize("name", sorted(modules()))
def test_imports_follow_the_stage_order(name: str) -> None:
    mine = stage(name)
    for target in imports(name, modules()[name]):
        assert stage(target) <= mine, (
            f"{name} (stage {mine}) imports {target} (stage {stage(target)})"
        )


def test_no_import_cycle() -> None:
    found = modules()
    graph = {
        name: imports(name, path, typing=False) - {"assistant"} for name, path in found.items()
    }
    done: set[str] = set()
    path: list[str] = []

    def visit(node: str) -> None:
        if node in path:
            cycle = path[path.index(node) :] + [node]
            raise AssertionError("import cycle: " + " -> ".join(cycle))
        if node in done:
            return
        path.append(node)
        for target in sorted(graph.get(node, ())):
            if not target.endswith("__init__"):
                visit(target)
        path.pop()
        done.add(node)

    for name in sorted(graph):
        visit(name)


def test_only_the_interfaces_render_with_rich() -> None:
    for name, path in modules().items():
        tree = tree_of(path)
        rich = any(
            isinstance(n, ast.ImportFrom)
            and (n.module or "").split(".")[0] == "rich"
            or isinstance(n, ast.Import)
            and any(a.name.split(".")[0] == "rich" for a in n.names)
            for n in ast.walk(tree)
        )
        assert not rich or stage(name) == STAGES.index("interfaces"), name


def test_the_reports_read_the_model_and_nothing_imports_back() -> None:
    found = modules()
    model = imports("assistant.audit.model", found["assistant.audit.model"])
    assert not model & {
        "assistant.audit.commands",
        "assistant.audit.report_md",
        "assistant.audit.report_html",
    }
    for report in ("report_md", "report_html"):
        got = imports(f"assistant.audit.{report}", found[f"assistant.audit.{report}"])
        assert "assistant.audit.model" in got
        assert not got & {"assistant.audit.commands", "assistant.audit.journal"} - {
            "assistant.audit.model"
        }
    commands = imports("assistant.audit.commands", found["assistant.audit.commands"])
    assert {"assistant.audit.report_md", "assistant.audit.report_html"} <= commands


#: The modules of a package split by what they hold, in the order its docstring
#: gives: each imports only those before it.
ORDERS = {
    "assistant.world.scenario": (
        "vocabulary",
        "terms",
        "statements",
        "reading",
        "grounding",
        "sources",
        "model",
        "messages",
        "loading",
    ),
    "assistant.language": (
        "clauses",
        "english",
        "grammar",
        "build",
        "understand",
        "meaning",
        "repair",
        "parse",
        "complete",
    ),
}


@pytest.mark.parametrize("package", sorted(ORDERS))
def test_the_modules_of_a_package_import_only_those_before_them(package: str) -> None:
    found = modules()
    order = ORDERS[package]
    inside = {
        n for n in found if n.startswith(package + ".") and n.count(".") == package.count(".") + 1
    }
    assert inside == {f"{package}.{m}" for m in order}, "a module not in ORDERS"
    for rank, module in enumerate(order):
        name = f"{package}.{module}"
        for target in imports(name, found[name]) & inside:
            before = order.index(target.rsplit(".", 1)[1])
            assert before < rank, f"{name} imports {target}, which comes after it"


def test_reading_a_journal_needs_none_of_the_session_stages() -> None:
    """``uatm audit`` reads and checks a journal without the grammar, the
    encodings or the reasoner: ``reading`` and ``chain`` import, anywhere in
    their code, only ``core`` and each other."""
    found = modules()
    for name in ("assistant.audit.reading", "assistant.audit.chain"):
        for target in imports(name, found[name]):
            assert target in {"assistant", "assistant.audit.chain"} or stage(target) == 0, (
                f"{name} imports {target}"
            )
