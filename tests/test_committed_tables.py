"""What the docs say of the committed table files, checked against the files.

The tables of ``docs/results/{tracking-variants,training-variants,any-robot,obstacle-checks}.json``
are generated from those files when the docs are built; the sentences beside them say what the
tables show. These tests read the same files, so a rerun that moves a figure past what a sentence
says fails here until the page is rewritten.
"""

from __future__ import annotations

from pathlib import Path

from powercube_snac.tables import Table, load_tables

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"


def _table(name: str, table: str) -> Table:
    return load_tables(RESULTS / f"{name}.json").table(table)


def _by_label(table: Table) -> dict[str, dict[str, object]]:
    headers = [column.header for column in table.columns]
    return {str(row[0]).strip("*"): dict(zip(headers, row)) for row in table.rows}


def test_tracking_with_the_guard_no_variant_grows_and_the_papers_rule_is_among_the_fewest_iterations() -> (
    None
):
    rows = _by_label(_table("tracking-variants", "tracking-variants"))
    iterations = {label: row["iterations / instant, guard"] for label, row in rows.items()}
    shipped = rows["shipped: eq. (16) as in the paper"]
    assert all(row["instants error grew, guard"] == 0 for row in rows.values())
    assert all(row["instants error grew, no guard"] > 0 for row in rows.values())
    fewest = min(iterations.values())
    for label in ("shipped: eq. (16) as in the paper", "mid-range Riccati start", "safeguard in training"):
        assert iterations[label] <= 1.005 * fewest, label
    assert iterations["always penalised"] > 1.3 * iterations["shipped: eq. (16) as in the paper"]
    assert rows["direction rule"]["paths ≤ 12 mm, guard"] < shipped["paths ≤ 12 mm, guard"]


def test_training_the_shipped_rates_beat_the_papers_number_and_the_normalised_step() -> None:
    rows = _by_label(_table("training-variants", "training-variants"))
    trained = "held-out residual, trained"
    shipped = rows["shipped: step 0.8 = 0.2/K²"][trained]
    assert shipped < rows["step 0.01 (the paper's number, in metres)"][trained]
    # The normalised step has the worst residual of the quadratic rows at the paper's budget.
    assert (
        rows["normalised (NLMS) step 0.01"][trained]
        > rows["step 0.01 (the paper's number, in metres)"][trained]
    )
    limit = rows["joint-limit, shipped: step 20 = 0.2/K²"][trained]
    assert limit < rows["joint-limit, step 0.01"][trained]
    assert all(row[trained] < row["held-out residual, Riccati start"] for row in rows.values()), (
        "every variant improves on its Riccati start"
    )


def test_any_robot_snac_ends_fewer_runs_below_1mm_and_two_arms_miss_the_median() -> None:
    table = _table("any-robot", "robots")
    rows = {str(row[0]).split()[0]: row for row in table.rows}
    assert sorted(rows) == ["panda", "so101", "talos", "tiago", "ur5"]
    assert all(row[4] < row[5] for row in rows.values()), "SNAC below 1 mm less often than minimum norm"
    assert all(rows[arm][3] < 1.0 for arm in ("panda", "ur5", "talos"))
    assert all(rows[arm][3] > 1.0 and rows[arm][1] == 40_000 for arm in ("tiago", "so101"))


def test_obstacles_the_clearance_critic_keeps_every_run_clear_at_no_loss_of_reach() -> None:
    few, quarter = _table("obstacle-checks", "first-stage").rows
    assert few[1] < 10 < 20 < quarter[1], "few of the box's configurations collide, then a quarter"
    for _, _, limit_hits, limit_reached, hits, reached in (few, quarter):
        assert hits == 0, "the clearance critic keeps every run clear"
        assert reached >= limit_reached, "at no loss of reach"
        assert limit_hits > 0, "where the joint-limit critic runs into the ball"
