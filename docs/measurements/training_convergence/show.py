"""Print the training-convergence measurements (results.jsonl, written by exp.py) as a table."""
import json
from pathlib import Path

print(f"{'tag':16s} {'model':5s} {'epochs':>6s} {'best':>5s} {'CPU s':>6s} {'train':>7s} {'val':>7s} {'val %':>6s} {'test':>7s}  overrides")
for line in (Path(__file__).parent / "results.jsonl").read_text().splitlines():
    d = json.loads(line)
    print(f"{d['tag']:16s} {d['model']:5s} {d['epochs']:6d} {d['best']:5d} {d['cpu']:6.1f} {d['train_rmse_mm']:7.4f} "
          f"{d['val_rmse_mm']:7.4f} {d['val_rmse_pct_of_max']:6.2f} {d['test_rmse_mm']:7.4f}  {' '.join(d['ov'])}")
