"""What an artefact's provenance names: the code and host that computed it, fixed when the
package was imported, however long the run and whatever was committed meanwhile."""
import json
import subprocess

from leakdem import io


def test_the_revision_is_the_one_at_import_not_at_write(monkeypatch):
    before = io.provenance({})["git_revision"]

    def new_head(*args, **kwargs):
        return subprocess.CompletedProcess(args, 0, stdout="f" * 40 + "\n", stderr="")

    monkeypatch.setattr(io.subprocess, "run", new_head)  # a commit made during the run
    assert io.git_revision() == before
    assert io.provenance({})["git_revision"] == before
    # a fresh process would see the new head
    monkeypatch.setattr(io, "_REVISION", [])
    assert io.git_revision() == "f" * 40


def test_the_versions_name_the_cpu_the_kernels_were_compiled_for(monkeypatch):
    import llvmlite.binding as llvm
    from numba.core import config as numba_config

    v = json.loads(io.provenance({})["versions"])
    assert v["llvm_cpu"] == (numba_config.CPU_NAME or llvm.get_host_cpu_name())
    assert isinstance(v["cpu"], str) and v["cpu"]
    monkeypatch.setattr(numba_config, "CPU_NAME", "generic")  # NUMBA_CPU_NAME=generic
    assert io.host_cpu()["llvm_cpu"] == "generic"
