"""The wheel: built from this checkout, installed in a fresh venv, run from elsewhere.

It needs the package index (for hatchling, clingo, lark, rich, prompt_toolkit);
pip's own cache makes a second run faster.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import venv
from pathlib import Path

import pytest
from conftest import ROOT

# One worker builds the wheel once (``--dist loadgroup``): not one build a worker.
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("wheel")]

PROBE = """
import json, sys, sysconfig
from pathlib import Path
import assistant, assistant.core.resources as r
site = Path(sysconfig.get_paths()["purelib"]).resolve()
print(json.dumps({
    "package": str(Path(assistant.__file__).resolve().parent),
    "site": str(site),
    "encodings": str(r.data_dir("encodings")),
    "grammar": str(r.grammar_path()),
    "scenario": str(r.default_scenario()),
}))
"""


def run(args: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    env = {
        k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME"}
    }
    env["XDG_STATE_HOME"] = str(cwd / "state")
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert done.returncode in (0, 1), f"{args}\n{done.stdout}\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh venv with the wheel of this checkout installed; its ``bin`` folder."""
    tmp = tmp_path_factory.mktemp("wheel")
    dist = tmp / "dist"
    built = subprocess.run(
        [sys.executable, "-m", "build", "--wheel", "--outdir", str(dist), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert built.returncode == 0, built.stdout + built.stderr
    [wheel] = dist.glob("uatm_assistant-*.whl")
    env_dir = tmp / "venv"
    # No pip of its own (this one installs into it: ``pip --python``), and no
    # byte code compiled at install: 5 s and 7 s less, of the test's 20.
    venv.EnvBuilder(with_pip=False, clear=True).create(env_dir)
    bin_dir = env_dir / ("Scripts" if os.name == "nt" else "bin")
    pip = run(
        [sys.executable, "-m", "pip", "--python", str(bin_dir / "python"), "install"]
        + ["--quiet", "--no-compile", str(wheel)],
        cwd=tmp,
    )
    assert pip.returncode == 0, pip.stderr
    return bin_dir


def test_wheel_contents(installed: Path, tmp_path: Path) -> None:
    import zipfile

    [wheel] = (installed.parent.parent / "dist").glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "assistant/_data/grammar/manager.lark" in names
    assert "assistant/_data/encodings/domain.lp" in names
    assert "assistant/_data/encodings/scenarios/paper.lp" in names
    assert not any("__pycache__" in n or n.startswith("tests/") for n in names)


def test_installed_package_uses_its_own_data(installed: Path, tmp_path: Path) -> None:
    done = run([str(installed / "python"), "-c", PROBE], cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    found = json.loads(done.stdout)
    package, site = Path(found["package"]), Path(found["site"])
    assert package.parent == site  # not the checkout
    assert not package.is_relative_to(ROOT)
    assert Path(found["encodings"]) == package / "_data" / "encodings"
    assert Path(found["encodings"]).is_relative_to(site)
    assert (Path(found["encodings"]) / "domain.lp").is_file()
    assert Path(found["grammar"]) == package / "_data" / "grammar" / "manager.lark"
    assert Path(found["grammar"]).is_file()


def test_installed_uatm_ask(installed: Path, tmp_path: Path) -> None:
    done = run(
        [str(installed / "uatm"), "ask", "--json", "Which agents are covered by UATM 1?"],
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    reply = json.loads(done.stdout)
    assert reply["agents"] == [1, 2, 4, 5]
    assert "Traceback" not in done.stderr
    assert str(ROOT) not in done.stderr  # nothing read from the checkout


def test_installed_uatm_replay(installed: Path, tmp_path: Path) -> None:
    done = run(
        [str(installed / "uatm"), "replay", str(ROOT / "transcripts" / "paper.txt"), "--check"],
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    paper = ROOT / "transcripts" / "paper.txt"
    total = sum(line.startswith(">") for line in paper.read_text().splitlines())
    assert done.stderr.splitlines()[-1] == f"all {total} replies match"
