"""The controller comparison of docs/controllers.md, asserted from the measured numbers
(issue 13, section 3).

PD, MRAC, CMRAC and PMRAC fly the same hover runs through fmpy (``quadsim.compare``, the
shorter :data:`quadsim.compare.SHORT` lengths): a sudden 10% thrust drop, the gradual loss
of a battery cycle (time-compressed), R0 noise and a discrete gust. The adaptive laws run
with their defaults: ``gamma_theta = 0`` derives each law's gain for the same dominant
estimation time constant ``adapt.tau`` = 1 s, with the same position gains.

What the docs claim, and these tests assert:

- every adaptive law loses less altitude than the PD after the drop and is back within
  1 cm sooner;
- at equal dominant time constant no estimate overshoots the drop;
- MRAC and CMRAC learn the drop and follow the battery's loss faster than PMRAC: their
  estimation loop goes through the PD loop, whose zero at -(p_pv/p_vv + l_p) leaves the
  dominant root a smaller share of the response, and their ramp lag is about half of
  PMRAC's (0.59 s and 0.63 s against 1.11 s, docs/controllers.md); so their peak position
  errors after the drop are smaller too;
- a gust is learned as thrust loss by every law alike (the paper's caveat: the estimator
  cannot tell wind from battery); the false loss is the gust's vertical drag over the
  thrust, within 25%;
- R0 noise moves the loss by less than the estimate's accuracy: every estimate is within
  0.002 of the truth.

``pytest -s`` prints the table.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadsim import compare as cmp

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")


@pytest.fixture(scope="module")
def table():
    runs, rows = cmp.compare(lengths=cmp.SHORT)
    print("\n\n" + cmp.markdown_table(rows))
    return {(m["scenario"], m["controller"]): m for m in rows}, runs


ADAPTIVE = ("mrac", "cmrac", "pmrac")


def test_no_run_crashes(table):
    rows, _ = table
    assert len(rows) == len(cmp.SCENARIOS) * len(cmp.CONTROLLERS)
    assert not any(m["crashed"] for m in rows.values())


def test_every_adaptive_law_beats_pd_after_the_drop(table):
    rows, _ = table
    pd = rows[("drop", "pd")]
    for law in ADAPTIVE:
        m = rows[("drop", law)]
        assert m["peak_pos"] < pd["peak_pos"], law
        assert m["settle"] < pd["settle"], law


def test_no_estimate_overshoots_the_drop(table):
    rows, _ = table
    for law in ADAPTIVE:
        assert rows[("drop", law)]["est_overshoot"] < 0.02, law
        assert math.isfinite(rows[("drop", law)]["est_settle"]), law


def test_mrac_and_cmrac_learn_a_drop_faster_than_pmrac(table):
    rows, _ = table
    p = rows[("drop", "pmrac")]
    for law in ("mrac", "cmrac"):
        m = rows[("drop", law)]
        assert m["est_settle"] < p["est_settle"], law
        assert m["peak_pos"] < p["peak_pos"], law
        assert m["settle"] < p["settle"], law


def test_mrac_and_cmrac_follow_the_battery_closer_than_pmrac(table):
    """The ramp lag ratio is 1.11 / 0.59 = 1.9 (PMRAC / MRAC) while the loss rises
    steadily; the steep end of the cycle is no ramp, so only the order and a ratio above
    1.3 are asserted on the maximum error."""
    rows, _ = table
    p = rows[("battery", "pmrac")]
    for law in ("mrac", "cmrac"):
        m = rows[("battery", law)]
        assert m["est_rms"] < p["est_rms"], law
        assert p["est_max"] > 1.3 * m["est_max"], law


def test_a_gust_is_learned_as_thrust_loss_by_every_law_alike(table):
    rows, runs = table
    g = cmp.Gust()
    run = next(r for r in runs if r.scenario == "gust" and r.name == "pmrac")
    loss = run.r["plant.thrust_loss"][-1]
    hover_thrust = 0.8 * 9.81 / (1.0 - loss)
    f_z = g.force(g.start + g.rise, -cmp_z(run))[2]
    predicted = f_z / (hover_thrust + f_z)
    false = [rows[("gust", law)]["est_overshoot"] for law in ADAPTIVE]
    for law, x in zip(ADAPTIVE, false):
        assert x == pytest.approx(predicted, rel=0.25), law
    assert max(false) < 1.1 * min(false)


def cmp_z(run) -> float:
    return float(run.r["plant.pos.z"][run.r["time"] < run.t0][-1])


def test_r0_noise_stays_below_the_estimate_accuracy(table):
    rows, _ = table
    for law in ADAPTIVE:
        assert rows[("r0_noise", law)]["est_max"] < 0.002, law


def test_the_command_writes_the_table_and_figures(tmp_path, table):
    _, runs = table
    rows = [cmp.metrics(r) for r in runs]
    files = cmp.write(runs, rows, tmp_path)
    names = {p.name for p in files}
    assert names == set(cmp.output_files(cmp.SCENARIOS))
    text = (tmp_path / "comparison.md").read_text()
    assert text.count("\n") == 2 + len(rows)
    for p in files:
        assert p.stat().st_size > 0
    csv_rows = (tmp_path / "comparison.csv").read_text().splitlines()
    assert len(csv_rows) == 1 + len(rows)


def test_gust_profile_is_the_one_minus_cosine_shape():
    g = cmp.Gust(speed=(2.0, 0.0, 1.0), start=1.0, rise=0.5, hold=1.0)
    assert g.shape(0.9) == 0.0 and g.shape(1.0) == 0.0
    assert g.shape(1.25) == pytest.approx(0.5)
    assert g.shape(1.5) == pytest.approx(1.0) and g.shape(2.4) == 1.0
    assert g.shape(2.75) == pytest.approx(0.5)
    assert g.shape(3.0) == pytest.approx(0.0, abs=1e-12) and g.shape(9.0) == 0.0
    f = g.force(2.0, 0.0)
    assert f[0] == pytest.approx(0.5 * 1.225 * 0.01 * 4.0)
    assert f[2] == pytest.approx(0.5 * 1.225 * 0.04 * 1.0)
    # Drag opposes nothing but follows the wind: a wind from the other side pushes back.
    back = cmp.Gust(speed=(-2.0, 0.0, -1.0)).force(3.5, 0.0)
    assert back[0] < 0.0 and back[2] < 0.0 and back[1] == 0.0


def test_quadsim_has_the_compare_subcommand(tmp_path, capsys):
    from quadsim import cli

    with pytest.raises(SystemExit) as e:
        cli.main(["compare", "--help"])
    assert e.value.code == 0
    assert "--scenario" in capsys.readouterr().out
    # An existing result is not overwritten without --force (nothing is flown).
    (tmp_path / "comparison.md").write_text("x")
    assert cli.main(["compare", "--out", str(tmp_path), "--scenario", "drop"]) != 0
    assert "--force" in capsys.readouterr().err
    assert (tmp_path / "comparison.md").read_text() == "x"


def test_the_adaptation_gate_is_still_needed():
    """docs/controllers.md, "The adaptation gate": on the far lawnmower, with the attitude
    loop separated from the position loop (att.k = 38 1/s), MRAC and CMRAC without the gate
    learn the tilt of a lawnmower turn (at 36.5 s) as lost thrust beyond the estimate's 0.01
    band (0.017 and 0.015 measured); with the derived gate, sqrt(0.02) = 0.14 rad, they stay
    well within it. PMRAC stays within the band either way. The first 40 s show it."""
    for kind in (2, 3):
        gated = cmp.gate_run(kind, 38.0, 3.5, 0.14, t_end=40.0)
        free = cmp.gate_run(kind, 38.0, 3.5, 10.0, t_end=40.0)
        assert gated["est_max"] < 0.01 and math.isnan(gated["crash_time"]), (kind, gated)
        assert free["est_max"] > 0.01, (kind, free)
    gated = cmp.gate_run(4, 38.0, 3.5, 0.14, t_end=40.0)
    free = cmp.gate_run(4, 38.0, 3.5, 10.0, t_end=40.0)
    assert gated["est_max"] < free["est_max"] < 0.01, (gated, free)
