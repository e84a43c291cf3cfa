"""``.. example-docstring:: path``: the module docstring of an example script as text.

The gallery pages show each script's own description without importing or
running it: the docstring is read with :mod:`ast` and parsed as reStructuredText
in place, and the script becomes a dependency of the page (editing it rebuilds
the page).
"""
import ast
import os

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective


class ExampleDocstring(SphinxDirective):
    required_arguments = 1
    has_content = False

    def run(self):
        rel, path = self.env.relfn2path(self.arguments[0], self.env.docname)
        if not os.path.isfile(path):
            raise self.error(f"example-docstring: no file {self.arguments[0]!r}")
        with open(path, encoding="utf-8") as fh:
            doc = ast.get_docstring(ast.parse(fh.read(), filename=path))
        if not doc:
            raise self.error(f"example-docstring: {self.arguments[0]!r} has no module docstring")
        self.env.note_dependency(rel)
        lines = StringList(doc.splitlines(), source=path)
        container = nodes.container(classes=["example-docstring"])
        self.state.nested_parse(lines, self.content_offset, container)
        return [container]


def setup(app):
    app.add_directive("example-docstring", ExampleDocstring)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
