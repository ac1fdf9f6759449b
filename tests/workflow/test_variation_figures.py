"""Figures V1-V4 (cases by defect position, layered ground) on synthetic artefacts: drawn
when the study holds the variation, a placeholder with the reason when it does not, and
the numbers they print are the artefacts' own."""
from __future__ import annotations

import re

import h5py
import numpy as np
import pytest

import fabricate
from leakdem import defects
from leakdem.report import figures
from leakdem.report.study import Study

VARIATIONS = ("figV1_settlement_by_defect", "figV2_erosion_by_defect", "figV3_layers_map", "figV4_eroded_by_layer")
INTERFACE = 0.5  # m, in the 0.8 m synthetic box


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A uniform bed with a crown and a 45 deg case; a two-layer bed with one crown case
    whose removed grains come from both layers."""
    root = tmp_path_factory.mktemp("variations")
    g = fabricate.GEOM
    out = {"bed": fabricate.make_bed(root / "bed.h5"),
           "crown": fabricate.make_case(root / "crown.h5", "crown", 0.15, 4.0, gwl_max=4.0),
           "shoulder": fabricate.make_case(root / "shoulder.h5", "shoulder", 0.15, 4.0, gwl_max=4.0,
                                           defects=[(0.3 * g["pipe_diameter"], 45.0)]),
           "layered_bed": fabricate.make_bed(root / "layered_bed.h5", interfaces=[INTERFACE]),
           "layered": fabricate.make_case(root / "layered.h5", "2", 0.15, 4.0, gwl_max=4.0, interfaces=[INTERFACE])}
    with h5py.File(out["layered_bed"]) as f:
        layer = f["particles/layer"][()]
    with h5py.File(out["layered"], "r+") as f:
        n = f["removed/id"].size
        both = np.concatenate([np.flatnonzero(layer == 0)[: n - n // 3], np.flatnonzero(layer == 1)[: n // 3]])
        f["removed/id"][...] = both
    return out


def _draw(monkeypatch, study, name, tmp_path):
    """Draw one figure; return every text it shows (titles, legends, labels, annotations)."""
    seen = []
    real = figures._save

    def keep(fig, path):
        for ax in fig.axes:
            seen.append(ax.get_title())
            leg = ax.get_legend()
            seen.extend([t.get_text() for t in (leg.get_texts() if leg else ())] + [t.get_text() for t in ax.texts])
        seen.extend(t.get_text() for leg in fig.legends for t in leg.get_texts())
        seen.append(fig._suptitle.get_text() if fig._suptitle else "")
        seen.append(fig)
        return real(fig, path)
    monkeypatch.setattr(figures, "_save", keep)
    status = figures.make_figures(study, tmp_path, only=[name])
    assert status == {name: None}, status
    assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    return [t for t in seen if isinstance(t, str)], seen[-1]


def test_defect_figures_mark_the_openings_and_print_the_artefacts_numbers(files, monkeypatch, tmp_path):
    s = Study({"crown": [files["crown"]], "shoulder": [files["shoulder"]]}, files["bed"])
    assert [r.names[0] for r in s.defect_comparison()] == ["crown", "shoulder"]
    texts, fig = _draw(monkeypatch, s, "figV1_settlement_by_defect", tmp_path)
    sh = next(r for r in s.runs if r.names == ["shoulder"])
    t_ev = figures._eval_time(s, s.baseline())
    k = sh.sample_index(t_ev)
    with h5py.File(files["shoulder"]) as f:
        prof = f["surface/s"][k]
        xs = f["surface/x"][()]
    line = next(t for t in texts if t.startswith("case shoulder: W = 15 cm") and "at 45 deg" in t)
    smax, xmax = map(float, re.search(r"max ([\d.e+-]+) m at x = ([\d.]+) m", line).groups())
    assert smax == pytest.approx(prof.max(), rel=2e-3) and xmax == pytest.approx(xs[np.argmax(prof)], abs=6e-3)
    # The shoulder's opening is drawn where leakdem.defects puts it on this pipe.
    g = fabricate.GEOM
    ends = defects.chord_ends(g["pipe_x"], g["pipe_z"], 0.5 * g["pipe_diameter"], 0.3 * g["pipe_diameter"], 45.0)
    drawn = [ln for ln in fig.axes[1].get_lines() if ln.get_label().startswith("case shoulder, opening")]
    assert len(drawn) == 1
    assert np.allclose(np.column_stack(drawn[0].get_data()), np.array(ends))
    xm = defects.mouth(g["pipe_x"], g["pipe_z"], 0.5 * g["pipe_diameter"], 45.0)[0]
    assert any(np.allclose(ln.get_xdata(), xm) for ln in fig.axes[0].get_lines())  # its vertical, in (a)

    texts, _ = _draw(monkeypatch, s, "figV2_erosion_by_defect", tmp_path)
    with h5py.File(files["shoulder"]) as f:
        end = f["series/removed_mass"][-1]
    line = next(t for t in texts if t.startswith("case shoulder") and "kg/m at the end" in t)
    assert float(re.search(r"([\d.e+]+) kg/m at the end", line).group(1)) == pytest.approx(end, rel=1e-3)


def test_layer_figures_draw_the_interfaces_and_split_the_eroded_mass_by_layer(files, monkeypatch, tmp_path):
    s = Study({"2": [files["layered"]]}, files["layered_bed"])
    texts, _ = _draw(monkeypatch, s, "figV3_layers_map", tmp_path)
    assert f"configured interface {INTERFACE:.3f} m" in texts
    assert f"interface measured in the bed (t = 0) {INTERFACE + 0.004:.3f} m" in texts

    texts, _ = _draw(monkeypatch, s, "figV4_eroded_by_layer", tmp_path)
    with h5py.File(files["layered_bed"]) as f:
        layer_of = dict(zip(f["particles/id"][()].tolist(), f["particles/layer"][()].tolist()))
    with h5py.File(files["layered"]) as f:
        ids, mass, kind = f["removed/id"][()], f["removed/mass"][()], f["removed/kind"][()]
        total = f["series/removed_mass"][-1]
    top = sum(m for i, m, k in zip(ids, mass, kind) if k == 1 and layer_of[int(i)] == 1)
    assert 0 < top < mass.sum()
    # The last bar (the end) prints the upper layer's mass and share, as the artefacts give them.
    bars = [t for t in texts if re.fullmatch(r"[\d,]+\n\(\d+ %\)", t)]
    printed = [float(t.split("\n")[0].replace(",", "")) for t in bars]
    assert round(top) in printed
    assert f"({100 * top / total:.0f} %)" in " ".join(bars)


def test_studies_without_the_variation_get_placeholders_with_the_reason(files, tmp_path):
    s = Study({"crown": [files["crown"]]}, files["bed"])
    status = figures.make_figures(s, tmp_path, only=list(VARIATIONS))
    assert "away from the crown" in status["figV1_settlement_by_defect"]
    assert "away from the crown" in status["figV2_erosion_by_defect"]
    for name in ("figV3_layers_map", "figV4_eroded_by_layer"):
        assert "no ground layers" in status[name]
    assert all((tmp_path / f"{n}.png").exists() for n in VARIATIONS)
    # A layered bed whose removed ids are not its grains cannot be split: said, not guessed.
    with h5py.File(files["layered"]) as f:
        n = f["removed/id"].size
    foreign = tmp_path / "foreign.h5"
    fabricate.make_case(foreign, "2", 0.15, 4.0, gwl_max=4.0, interfaces=[INTERFACE])
    with h5py.File(foreign, "r+") as f:
        f["removed/id"][...] = np.arange(n) + 10 ** 6
    status = figures.make_figures(Study({"2": [foreign]}, files["layered_bed"]), tmp_path, only=["figV4_eroded_by_layer"])
    assert "removed ids are not in" in status["figV4_eroded_by_layer"]


def test_drawing_figures_leaves_matplotlibs_settings_to_the_caller(files, tmp_path):
    # The figures' style (constrained layout) applies while they are drawn only: a plot made
    # afterwards in the same process (the verification gallery's tight layout with a
    # colorbar) must not inherit it.
    import matplotlib
    before = {k: matplotlib.rcParams[k] for k in figures.STYLE}
    figures.make_figures(Study({"crown": [files["crown"]]}, files["bed"]), tmp_path,
                         only=["figV1_settlement_by_defect", "fig13_settlement_by_W"])
    assert {k: matplotlib.rcParams[k] for k in figures.STYLE} == before
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots()
    fig.colorbar(ax.scatter([0, 1], [0, 1], c=[0, 1]), ax=ax)
    fig.tight_layout()  # raised RuntimeError when the figures had switched on constrained layout
    plt.close(fig)
