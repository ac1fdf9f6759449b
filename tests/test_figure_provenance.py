"""A figure written as a run output carries its run in its own file (PNG text chunks), as
a Markdown or CSV run output does, and ``carried_provenance`` reads it back."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from leakdem.io import carried_provenance, run_output_fields, save_figure  # noqa: E402


def _figure():
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [1, 0])
    return fig


def test_a_png_carries_date_revision_machine_and_command(tmp_path):
    path = tmp_path / "fig.png"
    save_figure(_figure(), path, 40, command="snakemake -j2 ladder")
    assert carried_provenance(path) == {**run_output_fields(), "command": "snakemake -j2 ladder"}


def test_a_png_written_without_it_names_nothing(tmp_path):
    # The same figure through plain savefig: nothing to read, so the manual says "the file
    # names no machine" (the check can fail).
    path = tmp_path / "plain.png"
    _figure().savefig(path, dpi=40)
    assert carried_provenance(path) == {}
    assert carried_provenance(tmp_path / "not_a_png.png") == {}  # no file: nothing, no error


def test_other_formats_are_written_as_matplotlib_writes_them(tmp_path):
    path = tmp_path / "fig.svg"
    save_figure(_figure(), path, 40)
    assert path.read_text().lstrip().startswith("<?xml")
