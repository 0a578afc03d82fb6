"""The paper's table: the records `paddysim table --json` prints."""

import json

import paddysim


def test_the_table_is_the_clis(cli, tmp_path, ticker):
    with ticker() as t:
        records = paddysim.table(seeds=1, progress=False)
    t.check_ran_throughout()
    p = cli("table", "--seeds", "1", "--json", "--no-figures", "--out", tmp_path)
    assert records.json + "\n" == p.stdout
    assert list(records) == json.loads(p.stdout)
    assert len(records) == 27
    assert {r["speed_mps"] for r in records} == {0.3, 0.7, 1.2}
