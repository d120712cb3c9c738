"""What the on-disk cache keys depend on (wingbeat.cache): the source's contents, and every argument of a question."""

import json

import pytest

from wingbeat import cache


@pytest.fixture
def sources(tmp_path, monkeypatch):
    """A stand-in package folder: source_fingerprint hashes the .py files beside cache.py."""
    (tmp_path / "cache.py").write_text("# the cache\n")
    (tmp_path / "vehicle.py").write_text("x = 1\n")
    monkeypatch.setattr(cache, "__file__", str(tmp_path / "cache.py"))
    cache.source_fingerprint.cache_clear()
    yield tmp_path
    cache.source_fingerprint.cache_clear()


def _fingerprint():
    cache.source_fingerprint.cache_clear()
    return cache.source_fingerprint()


def test_the_source_fingerprint_follows_every_files_contents(sources):
    """An edit of any module's contents (same names, same sizes) gives another fingerprint, and so
    other cache keys; the same contents give the same one; a file that is not Python changes nothing."""
    before, key = _fingerprint(), cache.key("trim", {"a": 1})
    assert _fingerprint() == before
    (sources / "vehicle.py").write_text("x = 2\n")
    edited = _fingerprint()
    assert edited != before and cache.key("trim", {"a": 1}) != key
    (sources / "cache.py").write_text("# the cachE\n")
    assert _fingerprint() not in (before, edited)
    (sources / "cache.py").write_text("# the cache\n")
    assert _fingerprint() == edited  # back to the same contents: the same fingerprint
    (sources / "notes.txt").write_text("not code")
    assert _fingerprint() == edited


def test_the_forces_answer_cache_tells_every_argument_apart(tmp_path, monkeypatch, capsys):
    """`wingbeat forces` stores its answer under a key of all it was asked: each different question is
    computed (here by a stand-in that echoes the question), the same one is answered from the cache."""
    from wingbeat.analysis import forcemap
    from wingbeat.cli import main

    monkeypatch.setenv(cache.ENV, str(tmp_path))
    asked = []

    def point_forces(p, k_rot, psi0):
        asked.append((k_rot, psi0, p.wing.b_psi))
        return {"k_rot": k_rot, "psi0": psi0, "b_psi": p.wing.b_psi}

    monkeypatch.setattr(forcemap, "point_forces", point_forces)
    questions = [["--k-rot", "3e-3", "--psi0", "-10"], ["--k-rot", "3e-3", "--psi0", "5"],
                 ["--k-rot", "4e-3", "--psi0", "-10"], ["--k-rot", "3e-3", "--psi0", "-10", "--set", "wing.b_psi=6e-6"]]
    expected = [(3e-3, -10.0, None), (3e-3, 5.0, None), (4e-3, -10.0, None), (3e-3, -10.0, 6e-6)]
    for argv, (k, psi0, b_psi) in zip(questions * 2, expected * 2):  # each question twice
        assert main(["forces", *argv, "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert (out["k_rot"], out["psi0"]) == (k, psi0)
        assert b_psi is None or out["b_psi"] == b_psi
    assert len(asked) == len(questions) and len({a for a in asked}) == len(questions)  # the second round: cached


def test_the_shipped_trims_key_ignores_comments_and_blank_lines_but_not_code():
    """A comment or blank line added to a trim source keeps the shipped trim in use; any change of the
    code (a digit, a name, a string, a docstring) does not.  A '#' inside a string is code."""
    from wingbeat.sim.trim import code_without_comments

    code = 'def f(x):\n    """Lift."""\n    return 2 * x + len("#1")\n'
    commented = '# heading\r\n\r\ndef f(x):  # why\r\n    """Lift."""\r\n    # a step\r\n    return 2 * x + len("#1")  \r\n'
    assert code_without_comments(commented) == code_without_comments(code)
    for edit in ('2 * x', '3 * x'), ('x +', 'y +'), ('"#1"', '"#2"'), ('Lift', 'Thrust'):
        assert code_without_comments(code.replace(*edit)) != code_without_comments(code), edit
