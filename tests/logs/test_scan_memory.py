"""The scanner's arrays are reused from one block to the next (``reader._scan_arrays``) only where nothing holds
the rows of the block before: a chunk kept (or a view of its rows) keeps its values whatever is read after it."""

from __future__ import annotations

import numpy as np

from smasense.logs import reader


def test_chunks_held_keep_their_rows_while_later_blocks_are_read(tmp_path, monkeypatch):
    monkeypatch.setattr(reader, "BLOCK_BYTES", 4096)  # about 200 rows a block: the log is read in many
    rows = np.arange(5000)
    counts = np.stack([rows, 10000 + rows % 977, 20000 + rows % 1013, 13000 + rows % 499], axis=1)
    path = tmp_path / "log.csv"
    path.write_text("sample,v_adc,i_adc,laser_adc\n" + "".join(",".join(map(str, r)) + "\n" for r in counts))
    fmt, _, chunks = reader.iter_csv(path)
    held = list(chunks)  # every chunk alive at once, as a reader that keeps its rows until the end
    assert len(held) > 10
    values = np.concatenate([c.values for c in held])[:, fmt.slot]
    np.testing.assert_array_equal(values, counts)
    # and a view of one column only, the rest dropped (what the row checks keep of a chunk whose rows are all good)
    fmt, _, chunks = reader.iter_csv(path)
    columns = [c.values[:, fmt.slot[1]] for c in chunks]
    np.testing.assert_array_equal(np.concatenate(columns), counts[:, 1])
