"""The documentation in ``docs/`` covers the package: every public module has an API
page, every example script a gallery page, every command a section of the CLI page.

Cheap checks on the sources only; the Sphinx build itself (``python -m sphinx -W
--keep-going -b html docs docs/_build/html``) runs in CI.
"""
import ast
import os
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

import hbgear

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
API = DOCS / "api"
EXAMPLES = ROOT / "examples"

# Direct children of ``hbgear`` that are not API pages of their own: the command line
# is documented by hand (docs/cli.rst), ``__main__`` is ``python -m hbgear``, and the
# ``frc_*`` modules are the implementation behind ``hbgear.frc``'s public names.
NOT_API_PAGES = {"cli", "__main__", "frc_points", "frc_result", "frc_branches"}
FRC_NAMES = ("frequency_response", "FRCOptions", "FRCResult")


def api_text():
    return "\n".join(p.read_text(encoding="utf-8") for p in sorted(API.glob("*.rst")))


def documented_modules():
    return set(re.findall(r"^\.\. (?:auto)?module:: (\S+)", api_text(), flags=re.M))


def public_modules():
    return sorted(m.name for m in pkgutil.iter_modules(hbgear.__path__)
                  if not m.name.startswith("_") and m.name not in NOT_API_PAGES)


def test_the_package_and_every_public_module_have_an_api_page():
    documented = documented_modules()
    missing = ["hbgear"] * ("hbgear" not in documented)
    missing += [f"hbgear.{name}" for name in public_modules() if f"hbgear.{name}" not in documented]
    assert not missing, f"no automodule in docs/api/ for {missing}"


def test_the_api_pages_name_only_public_modules():
    allowed = {"hbgear"} | {f"hbgear.{name}" for name in public_modules()}
    private = sorted(documented_modules() - allowed)
    assert not private, f"docs/api/ documents modules that are not public: {private}"


def test_every_api_page_is_in_the_api_toctree():
    index = (API / "index.rst").read_text(encoding="utf-8")
    entries = set(re.findall(r"^   (\S+)\s*$", index, flags=re.M))
    pages = {p.stem for p in API.glob("*.rst")} - {"index"}
    assert pages <= entries, f"API pages not in docs/api/index.rst: {sorted(pages - entries)}"


@pytest.mark.parametrize("name", sorted(hbgear.__all__))
def test_every_top_level_name_is_listed(name):
    assert f"``hbgear.{name}``" in (API / "hbgear.rst").read_text(encoding="utf-8")


@pytest.mark.parametrize("module", ["model", "timedomain", "hb", "shooting", "maps"])
def test_subpackages_documented_by_members_declare_all(module):
    # ``automodule:: hbgear.X`` with ``:members:`` documents a package's re-exported
    # names only through its ``__all__``; without it the page would be empty.
    mod = __import__(f"hbgear.{module}", fromlist=["__all__"])
    assert getattr(mod, "__all__", None), f"hbgear.{module} has no __all__"


def test_the_frc_page_documents_the_public_names():
    import hbgear.frc
    text = (API / "frc.rst").read_text(encoding="utf-8")
    for name in FRC_NAMES:
        assert hasattr(hbgear.frc, name), name
        assert re.search(rf"^\.\. auto(function|class):: {name}\s*$", text, flags=re.M), name


def example_scripts():
    return sorted(p.name for p in EXAMPLES.glob("*.py"))


@pytest.mark.parametrize("script", example_scripts())
def test_every_example_has_a_gallery_page(script):
    page = DOCS / "examples" / (Path(script).stem + ".rst")
    assert page.is_file(), f"no gallery page {page.relative_to(ROOT)}"
    text = page.read_text(encoding="utf-8")
    assert f".. literalinclude:: ../../examples/{script}" in text
    assert f".. example-docstring:: ../../examples/{script}" in text
    index = (DOCS / "examples" / "index.rst").read_text(encoding="utf-8")
    assert re.search(rf"^   {re.escape(Path(script).stem)}\s*$", index, flags=re.M)
    assert ast.get_docstring(ast.parse((EXAMPLES / script).read_text(encoding="utf-8")))


def test_every_gallery_page_has_its_script():
    stems = {Path(s).stem for s in example_scripts()}
    pages = {p.stem for p in (DOCS / "examples").glob("*.rst")} - {"index"}
    assert pages <= stems, f"gallery pages without a script: {sorted(pages - stems)}"


def test_every_command_has_a_section_on_the_cli_page():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-m", "hbgear", "--help"], env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    commands = re.search(r"\{([a-z,]+)\}", out.stdout).group(1).split(",")
    assert "simulate" in commands
    text = (DOCS / "cli.rst").read_text(encoding="utf-8")
    missing = [c for c in commands if not re.search(rf"^``hbgear {c}``\n-+$", text, flags=re.M)]
    assert not missing, f"docs/cli.rst has no section for {missing}"


def test_the_written_pages_speak_of_the_package_only():
    # The hand-written pages cite published work, not internal documents or trackers.
    banned = re.compile(r"\bSPEC\b|\bseeds? \d|\bseed file|\bissue \d|\bsession", re.I)
    hits = []
    for path in [DOCS / "conf.py", *DOCS.rglob("*.rst")]:
        if "_build" in path.parts:
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if banned.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not hits, "\n".join(hits)
