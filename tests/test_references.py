"""No module cites a document that is not part of hbgear.

The package's comments and docstrings state the physics directly, cite published
papers by title, or point to the theory pages of the documentation.  They must
not refer to the internal specification, to numbered source documents or to
numbered issues or work sessions, which a reader cannot follow.  This test walks
``hbgear/``, ``tests/``, ``examples/``, ``bench/`` and the notebooks of
``derivations/`` (the source of their cells) and fails on any such reference.

The only exceptions are the old names kept as aliases: the preset name
``"seed003"`` (quoted, as code and docstrings spell it), the constant
``SEED003`` and the old builder path ``hbgear.model.seed003.seed003_system`` (which a stored
map's manifest may name); identifiers such as ``seed003_system`` or ``fig_seed003_damping.py``
do not match the word patterns in the first place.
"""
import json
import os
import re

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FOLDERS = ("hbgear", "tests", "examples", "bench")
NOTEBOOKS = "derivations"
SUFFIXES = (".py", ".md", ".rst", ".txt")
SKIP_DIRS = {"__pycache__", "out", ".ipynb_checkpoints"}

# built from pieces so that this file does not match itself
_SEED = "se" + "ed"
PATTERNS = {
    "the internal specification": re.compile(r"\b" + "SP" + r"EC\b", re.IGNORECASE),
    "a numbered source document": re.compile(r"\b" + _SEED + r" ?0\d+\b", re.IGNORECASE),
    "an issue number": re.compile(r"\b" + "iss" + r"ue\s*#?\d+", re.IGNORECASE),
    "a session number": re.compile(r"\b" + "sess" + r"ion\s*#?\d+", re.IGNORECASE),
}
# the alias names that stay (exact spellings only), removed before the patterns run
_OLD = _SEED + "003"
ALLOWED = re.compile("|".join([re.escape(f'"{_OLD}"'), re.escape(f"'{_OLD}'"),
                               re.escape(f"``{_OLD}``"), r"\b" + _OLD.upper() + r"\b",
                               re.escape(f"hbgear.model.{_OLD}.")]))


def references(text):
    """``[(line number, what, matched text)]`` of the forbidden references in ``text``."""
    found = []
    for number, line in enumerate(text.splitlines(), start=1):
        line = ALLOWED.sub("", line)
        for what, pattern in PATTERNS.items():
            for m in pattern.finditer(line):
                found.append((number, what, m.group(0)))
    return found


def notebook_text(path):
    """The source of every cell of a notebook (outputs are not read)."""
    with open(path, encoding="utf-8") as fh:
        nb = json.load(fh)
    return "\n".join("".join(c.get("source", "")) for c in nb.get("cells", []))


def scanned_files():
    out = []
    for folder in FOLDERS:
        for dirpath, dirnames, files in os.walk(os.path.join(ROOT, folder)):
            dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS)
            out += [os.path.join(dirpath, f) for f in sorted(files) if f.endswith(SUFFIXES)]
    nbdir = os.path.join(ROOT, NOTEBOOKS)
    out += [os.path.join(nbdir, f) for f in sorted(os.listdir(nbdir)) if f.endswith(".ipynb")]
    return out


def test_the_check_can_fail():
    sp, sd = "SP" + "EC", _SEED
    bad = (f"as {sp} 1.1 says; see {sd} 003 and {sd}004, {sd.capitalize()} 000's plane "
           f"(iss" f"ue 5), {sp.lower()} 3, sess" "ion 12")
    kinds = [what for _, what, _ in references(bad)]
    assert kinds.count("the internal specification") == 2
    assert kinds.count("a numbered source document") == 3
    assert kinds.count("an issue number") == 1 and kinds.count("a session number") == 1
    # the kept aliases and ordinary words pass
    ok = (f'preset("{_OLD}"), ``{_OLD}``, {_OLD.upper()}, {_OLD}_system, fig_{_OLD}_damping.py, '
          f"rng {sd} 0, {sd}ed rows, special points, respect, the spectrum")
    assert references(ok) == []
    # an alias name in free prose is still a reference
    assert references(f"the {_OLD} study") != []


def test_the_walk_sees_the_package_tests_examples_and_notebooks():
    rel = {os.path.relpath(p, ROOT).replace(os.sep, "/") for p in scanned_files()}
    assert {"hbgear/model/params.py", "tests/test_references.py",
            "examples/fig_frc.py", "bench/bench_frc.py"} <= rel
    assert any(r.startswith("derivations/") and r.endswith(".ipynb") for r in rel)


@pytest.mark.parametrize("path", scanned_files(), ids=lambda p: os.path.relpath(p, ROOT))
def test_no_reference_to_internal_documents(path):
    if path.endswith(".ipynb"):
        text = notebook_text(path)
    else:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    found = references(text)
    assert not found, "\n".join(f"{os.path.relpath(path, ROOT)}:{n}: {what}: {m!r}"
                                for n, what, m in found)
