"""A case that goes unstable mid-run stops with an InstabilityError naming the step, the
particle and the quantity; the last good checkpoint survives and resumes to the end; no
artefact is written; the command line exits with 3."""
import h5py
import numpy as np
import pytest

from leakdem.cli import EXIT_RUN_FAILED, main
from leakdem.dem import Simulation
from leakdem.errors import InstabilityError
from leakdem.scenes.case import CaseRun


def _inject(monkeypatch, how):
    """After the first checkpoint is saved, break the state the way ``how`` says.

    overlap  : one grain driven down into the bed at 300 m/s (next step: overlap > r/2)
    energy   : the whole bed lifted at 25 m/s (no overlap; only the energy check sees it)
    timestep : the timestep forced to 5 x the critical estimate
    Returns a record of what was done (step, the grain's id and position)."""
    save = CaseRun._save_checkpoint
    done = {}

    def save_then_break(self, sim, *args):
        save(self, sim, *args)
        if done:
            return
        p = sim.p
        a = np.nonzero(p.alive)[0]
        i = a[np.argmin(np.hypot(p.x[a] - 0.5, p.z[a] - 0.45))]
        done.update(step=sim.step, id=int(p.ids[i]), x=float(p.x[i]), z=float(p.z[i]), r=float(p.r[i]),
                    rmax=float(p.r[a].max()), dt=sim.dt,
                    positions={int(p.ids[k]): (float(p.x[k]), float(p.z[k])) for k in a})
        if how == "overlap":
            p.vz[i] = -300.0
        elif how == "energy":
            p.vz[a] += 25.0
        else:
            sim.dt = 5.0 * sim.dt_critical

    monkeypatch.setattr(CaseRun, "_save_checkpoint", save_then_break)
    return done


QUANTITY = {"overlap": "overlap above", "energy": "kinetic energy", "timestep": "overlap above"}


@pytest.mark.parametrize("how", ["overlap", "energy", "timestep"])
def test_unstable_case_keeps_its_last_good_checkpoint(tiny, monkeypatch, how):
    run = tiny.run()
    out = tiny.root / f"unstable_{how}.h5"
    done = _inject(monkeypatch, how)
    cr = CaseRun(run, "dry", tiny.bed, out, progress=False)
    with pytest.raises(InstabilityError) as err:
        cr.execute()
    e = err.value
    msg = str(e)
    assert e.step > done["step"] and f"step {e.step}" in msg
    assert e.particle_id is not None and f"particle id {e.particle_id}" in msg
    assert QUANTITY[how] in e.quantity and e.quantity in msg
    if how == "overlap":
        # the driven grain or one it was driven into (it travels 300 m/s x dt per step)
        x, z = done["positions"][e.particle_id]
        reach = 2.0 * done["rmax"] + 300.0 * done["dt"] * (e.step - done["step"])
        assert np.hypot(x - done["x"], z - done["z"]) < reach
    assert not out.exists()
    ckpts = sorted(cr.work_dir.glob("checkpoint_*.h5"))
    assert [c.name for c in ckpts] == [f"checkpoint_{done['step']:012d}.h5"]
    with h5py.File(ckpts[0]) as f:
        sim = Simulation.read_state(f["state"])
    assert sim.step == done["step"]
    assert np.all(np.isfinite(sim.p.x)) and np.all(np.isfinite(sim.p.vz))
    sim.check_energy()  # the surviving checkpoint is a good state
    # ... and a resumed run finishes from it (the breakage was injected, not in the state).
    monkeypatch.undo()
    summary = CaseRun(run, "dry", tiny.bed, out, progress=False).execute(resume=True)
    assert out.exists() and abs(summary["mass_balance_error"]) < 1e-12
    assert not list(cr.work_dir.glob("checkpoint_*.h5"))


def test_cli_exit_code_for_an_unstable_case(tiny, monkeypatch, caplog):
    cfg = tiny.config_file("unstable.yaml")
    out = tiny.root / "unstable_cli.h5"
    done = _inject(monkeypatch, "overlap")
    rc = main(["-q", "case", "--config", str(cfg), "--bed", str(tiny.bed), "--case", "dry", "--out", str(out)])
    assert rc == EXIT_RUN_FAILED == 3
    assert any("unstable at step" in r.getMessage() for r in caplog.records)
    assert not out.exists()
    work = out.with_suffix(".work")
    assert [c.name for c in work.glob("checkpoint_*.h5")] == [f"checkpoint_{done['step']:012d}.h5"]
