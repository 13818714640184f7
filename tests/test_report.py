"""docs/REPORT.md is exactly what `codesign study report --out docs` writes from the stored
results under docs/, and the report follows what is stored."""
import shutil

from codesign import report
from codesign.cli import main

from .conftest import ROOT


def test_docs_report_is_regenerated_exactly_from_the_stored_results(monkeypatch):
    monkeypatch.chdir(ROOT)
    assert report.assemble("docs") == (ROOT / "docs" / "REPORT.md").read_text()


def test_the_report_follows_the_stored_summaries(tmp_path, monkeypatch, capsys):
    docs = tmp_path / "docs"
    shutil.copytree(ROOT / "docs" / report.STUDIES_DIR, docs / report.STUDIES_DIR)
    monkeypatch.chdir(tmp_path)
    summary = docs / report.STUDIES_DIR / "media" / "summary.md"
    summary.write_text(summary.read_text().replace("## media", "## media (edited)"))
    assert main(["study", "report", "--out", "docs"]) == 0
    text = (docs / "REPORT.md").read_text()
    assert "## media (edited)" in text
    assert "## drag × depth atlas" not in text          # no atlas stored in this copy
    for name in ("stiffness-sweep", "joint-wise", "torque-cost", "body-drag", "drag-depth",
                 "fabrication"):
        assert f"## {name}" in text and f"({report.STUDIES_DIR}/{name}/" in text
