"""The sensitivity run: variants as --set overrides, the preset's outcomes, resume, table and chart."""

import math

import numpy as np
import pytest

from wingbeat.cli import main
from wingbeat.studies.sensitivity import OUTCOMES, VALUES, _sets, _write_variant, make_config, run_sensitivity, run_variant


def test_each_variant_scales_one_value():
    config = make_config(seeds=1)
    assert len(config.variants) == 1 + 2 * len(VALUES) and _sets(config, 0) == ()
    labels = [label for label, _ in VALUES]
    k = labels.index("roll low-pass (Eq 38)")
    assert _sets(config, 1 + 2 * k) == ("controller.roll_filter_s=0.07500000000000001",)
    assert _sets(config, 2 + 2 * k) == ("controller.roll_filter_s=0.125",)
    assert _sets(config, 1 + 2 * labels.index("U_0 magnitude")) == ("body.U_0=-0.00435",)  # the magnitude, same side


def test_the_presets_variant_flies_section_7():
    out = run_variant(make_config(seeds=2).model_dump_json(), 0)
    assert out["reorient_time_s"] == pytest.approx(2.53) and out["arrival_time_s"] == pytest.approx(4.16)
    assert out["recovery_time_s"] == pytest.approx(4.12) and out["final_error_m"] == pytest.approx(0.0112, abs=1e-4)
    assert out["successes"] in (0, 1, 2) and out["success_rate"] == out["successes"] / 2 and out["crashed"] == 0


def test_the_noisy_seeks_fly_section_7_4s_noise_and_the_configured_seeds(monkeypatch):
    """Section 7.4's noise is 2 mm of position and 1 deg of angle noise (the paper's text); each seed its own."""
    from wingbeat.sim import scenarios

    class Flown(Exception):
        pass

    def capture(setup, batch, **_):
        raise Flown(batch)

    monkeypatch.setattr(scenarios, "fly_batch", capture)
    with pytest.raises(Flown) as flown:
        run_variant(make_config(seeds=3).model_dump_json(), 0)
    noisy = flown.value.args[0][2:]
    assert [(sc.name, sc.noise_pos_mm, sc.noise_ang_deg) for sc in noisy] == [("target-seek", 2.0, 1.0)] * 3
    assert len({sc.seed for sc in noisy}) == 3


def test_variants_on_disk_are_not_recomputed(tmp_path):
    config = make_config(seeds=10)
    rng = np.random.default_rng(1)
    for i in range(len(config.variants)):  # as if a run had computed them all
        row = {name: float(rng.uniform(2, 5)) for name, _, _ in OUTCOMES}
        row.update(success_rate=0.7, successes=7.0, crashed=0.0, arrival_time_s=math.nan if i == 3 else 4.0)
        _write_variant(tmp_path, i, row)
    table = run_sensitivity(tmp_path, config, log=lambda m: None)  # flies nothing
    assert "| k_unit |" in table and "> 6" in table and "70% [40%, 89%]" in table
    assert (tmp_path / "tornado.png").stat().st_size > 10_000 and (tmp_path / "table.md").read_text().strip() == table


def test_a_different_run_in_the_folder_is_refused(tmp_path, capsys):
    run_sensitivity_args = ["sensitivity", "--out", str(tmp_path), "--seeds", "0"]
    assert main(run_sensitivity_args) == 2 and "--seeds" in capsys.readouterr().err
    (tmp_path / "sensitivity.json").write_text('{"config": {"seeds": 3}}')
    assert main(["sensitivity", "--out", str(tmp_path), "--seeds", "5"]) == 2
    assert "different sensitivity run" in capsys.readouterr().err
