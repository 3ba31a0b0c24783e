"""Regenerate src/myotact/data/example_replay.csv, the example recording for `myotact replay`.

    PYTHONPATH=src python scripts/make_example_recording.py
"""
from myotact.devices.replay import EXAMPLE, example_signals, write_input_csv

if __name__ == "__main__":
    EXAMPLE.parent.mkdir(parents=True, exist_ok=True)
    write_input_csv(EXAMPLE, example_signals(duration_s=8.0, seed=0))
    print(EXAMPLE)
