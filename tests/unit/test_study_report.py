"""The study report (docs/design-studies-analysis.md, "The study report"): one self-contained
file, every image with an alt text, the design table with every design, failures shown.

The folder is a real study folder written through the study store, one design at a time
(:meth:`enginemount.studies.store.StudyStore.write`), with made-up metric values, so the report
reads exactly what ``study run`` leaves.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from enginemount.cli import main
from enginemount.report.study import read_study_table, render, write_study_report
from enginemount.studies.designs import resolve, sample
from enginemount.studies.evaluate import DesignResult
from enginemount.studies.spec import validate_study_table
from enginemount.studies.store import StudyStore

METRICS = ["engine_mode_1_hz", "peak_transmitted_force_z_n"]


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    table = {
        "study": {"name": "report-<check>", "vehicle": "paper"},
        "variables": [
            {"path": "mounts.right.rates[2]", "scale": [0.8, 1.2]},
            {"path": "mounts.rear.rates[2]", "scale": [0.8, 1.2]},
        ],
        "sampler": {"kind": "latin-hypercube", "designs": 6, "seed": 2},
        "metrics": METRICS,
    }
    spec = resolve(validate_study_table(table), text="# the study file <as given>\n")
    designs = sample(spec)
    out = tmp_path_factory.mktemp("report") / "study"
    store = StudyStore.create(out, spec, designs)
    for k, design in enumerate(designs.ids[:5]):  # the last design stays pending
        values = designs.row(k, spec)
        if k == 2:
            store.write(
                DesignResult(design, values, "failed", "solver <diverged>", dict.fromkeys(METRICS, float("nan")))
            )
        else:
            store.write(DesignResult(design, values, "ok", "", {METRICS[0]: 5.0 + k, METRICS[1]: 1000.0 + 10 * k}))
    return out


def test_report_is_self_contained_with_alt_texts_and_every_design(folder: Path) -> None:
    result = CliRunner().invoke(main, ["study", "report", str(folder)])
    assert result.exit_code == 0, result.output
    text = (folder / "report.html").read_text()
    assert "http" not in text and 'src="' not in text and "<link" not in text and "<script" not in text
    images = re.findall(r"<img\b[^>]*>", text)
    assert images
    for tag in images:
        assert re.search(r"\balt='[^']+'", tag), tag
        assert re.search(r"\bsrc='data:image/png;base64,[A-Za-z0-9+/=]+'", tag), tag[:80]
    table = text[text.index("<table class='designs'>") :]
    table = table[: table.index("</table>")]
    for design in ("d0000", "d0001", "d0003", "d0004"):
        assert f"<td class='l'>{design}</td>" in table
    assert "d0005" not in table  # pending: counted, not listed
    assert "<tr class='failed'><td class='l'>d0002</td>" in table
    assert "failed: solver &lt;diverged&gt;" in table  # messages escaped
    assert "6 designs sampled by <code>latin-hypercube</code>: 4 done, 1 failed, 1 not computed yet" in text
    assert "<td>9</td><td>1040</td>" in table and "<th class='l'>mounts.rear.rates[2]</th>" in table
    assert "report-&lt;check&gt;" in text and "the study file &lt;as given&gt;" in text
    assert "Sensitivity" not in text and "Optimisation" not in text


def test_render_without_extras_and_the_table_values(folder: Path) -> None:
    study = read_study_table(folder)
    assert study.variables == ("mounts.right.rates[2]", "mounts.rear.rates[2]")
    assert study.metrics == tuple(METRICS)
    assert study.values["d0004"][METRICS[1]] == 1040.0
    assert study.values["d0002"][METRICS[0]] is None
    assert study.failures == {"d0002": "solver <diverged>"}
    html = render(study)
    assert html.startswith("<!DOCTYPE html>") and html.rstrip().endswith("</html>")


def test_write_study_report_of_a_folder_that_is_not_a_study(tmp_path: Path) -> None:
    from enginemount.errors import InputError

    with pytest.raises(InputError, match="not a study folder"):
        write_study_report(tmp_path)
    result = CliRunner().invoke(main, ["study", "report", str(tmp_path)])
    assert result.exit_code == 2 and "not a study folder" in result.output
