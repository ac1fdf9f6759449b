"""The ``study-outputs`` directive: the manual's list of run outputs, generated when the manual
is built from the studies' registry (``leakdem.studies.STUDIES``), each with the study that
makes it, its command, the pages that show it and the machine the committed file names."""
from __future__ import annotations

from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective


class StudyOutputs(SphinxDirective):
    has_content = False

    def run(self):
        import leakdem.studies.registry as registry
        from runoutput import carried_provenance
        root = Path(self.env.config.runoutput_repo)
        self.env.note_dependency(registry.__file__)
        lines = ["| run output | study | made by | shown in | its run's machine |", "|---|---|---|---|---|"]
        for s, o in registry.run_outputs():
            path = root / "docs" / "runs" / o.name
            own = carried_provenance(path) if path.is_file() else {}
            machine = own.get("machine", "not named in the file" if path.is_file() else "not made yet").replace("|", "/")
            what = f" ({o.what})" if o.what else ""
            made = f"`{s.command_text}`"
            pages = ", ".join(f"{{doc}}`{p}`" for p in s.pages)
            lines.append(f"| `{o.name}`{what} | {s.name} | {made} | {pages} | {machine} |")
        holder = nodes.container(classes=["study-outputs"])
        self.state.nested_parse(StringList(lines, source=registry.__file__), self.content_offset, holder)
        return [holder]


def setup(app):
    app.add_directive("study-outputs", StudyOutputs)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
