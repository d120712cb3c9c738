"""The import paths of before the package was put in folders still work, with a warning (issue 22)."""

import json
import subprocess
import sys
from pathlib import Path

import wingbeat
from wingbeat._moved import MOVED

# Run fresh: an old path warns on its first import in a process only.  Both spellings, each module.
CHECK = r"""
import importlib, json, sys, warnings
import wingbeat
from wingbeat._moved import MOVED

out = {}
for i, (old, new) in enumerate(sorted(MOVED.items())):
    short = old.split(".", 1)[1]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if i % 2:
            module = importlib.import_module(old)
        else:
            exec(compile(f"from wingbeat import {short} as module", __file__, "exec"), globals())
    again = importlib.import_module(old)  # a second import: no second warning
    first = new if isinstance(new, str) else new[0]
    out[old] = {"same": module is sys.modules[first] if isinstance(new, str) else module is again,
                "attribute": getattr(wingbeat, short) is module,
                "warnings": [(w.category.__name__, str(w.message), w.filename) for w in caught]}
print(json.dumps(out))
"""


def test_every_old_path_is_its_new_module_with_one_warning_naming_it(tmp_path):
    script = tmp_path / "old_paths.py"
    script.write_text(CHECK)
    result = json.loads(subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                                       check=True).stdout)
    assert sorted(result) == sorted(MOVED)
    for old, new in MOVED.items():
        got = result[old]
        assert got["same"] and got["attribute"], old
        assert len(got["warnings"]) == 1, (old, got["warnings"])
        category, message, filename = got["warnings"][0]
        assert category == "DeprecationWarning"
        assert old in message and all(p in message for p in ((new,) if isinstance(new, str) else new))
        assert filename == str(script)  # attributed to the importing line, not to the import machinery


def test_no_file_is_left_at_an_old_path_and_every_new_path_is_one():
    package = Path(wingbeat.__file__).parent
    for old, new in MOVED.items():
        assert not (package / f"{old.split('.', 1)[1]}.py").exists(), old
        for path in (new,) if isinstance(new, str) else new:
            assert (package.parent / (path.replace(".", "/") + ".py")).is_file(), path


def test_patching_through_an_old_path_patches_the_module(monkeypatch):
    import importlib
    import warnings

    from wingbeat.sim import scenarios

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        old = importlib.import_module("wingbeat.scenarios")
    monkeypatch.setattr(old, "ticks", lambda *a: "patched")
    assert scenarios.ticks() == "patched"


def test_the_source_fingerprint_sees_an_edit_in_any_folder(tmp_path):
    """The cache's code hash covers the modules in the folders, not only those at the top."""
    import shutil

    shutil.copytree(Path(wingbeat.__file__).parent, tmp_path / "wingbeat",
                    ignore=shutil.ignore_patterns("__pycache__"))
    code = "from wingbeat.cache import source_fingerprint; print(source_fingerprint())"

    def fingerprint():
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                              env={"PYTHONPATH": str(tmp_path), "PATH": ""}).stdout

    before = fingerprint()
    assert fingerprint() == before
    with open(tmp_path / "wingbeat" / "physics" / "wing.py", "a") as f:
        f.write("# an edit\n")
    assert fingerprint() != before
