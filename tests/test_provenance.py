"""hrtgl/provenance.py: the commit and source state of an installed package (no checkout)."""
from hrtgl import provenance


def installed_at(tmp_path, monkeypatch, commit_line):
    pkg = tmp_path / "site-packages" / "hrtgl"
    pkg.mkdir(parents=True)
    (pkg / "_install_commit.txt").write_text(commit_line + "\n")
    monkeypatch.setattr(provenance, "PACKAGE", pkg)


def test_installed_package_reports_the_install_commit_and_its_state(tmp_path, monkeypatch):
    installed_at(tmp_path, monkeypatch, "abc1234")
    assert provenance.git_commit() == "abc1234"
    assert provenance.source_state() == {"commit": "abc1234", "dirty": False}
    installed_at(tmp_path / "b", monkeypatch, "abc1234+uncommitted")
    assert provenance.source_state() == {"commit": "abc1234+uncommitted", "dirty": True}
