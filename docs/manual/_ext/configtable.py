"""The ``config-table`` directive: the configuration reference, generated when the manual
is built from ``workflow/schemas/config.schema.yaml`` and ``config/config.yaml``
(``leakdem.docs.config_table``), so the page never falls behind the schema."""
from __future__ import annotations

from pathlib import Path

from docutils.statemachine import StringList
from docutils import nodes
from sphinx.util.docutils import SphinxDirective


class ConfigTable(SphinxDirective):
    has_content = False

    def run(self):
        from leakdem.docs import PROFILE, SCHEMA, config_table
        root = Path(self.env.config.runoutput_repo)
        for rel in (SCHEMA, PROFILE):
            self.env.note_dependency(str(root / rel))
        text = config_table(root)
        holder = nodes.container(classes=["config-table"])
        self.state.nested_parse(StringList(text.splitlines(), source=str(root / SCHEMA)), self.content_offset, holder)
        return [holder]


def setup(app):
    app.add_directive("config-table", ConfigTable)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
