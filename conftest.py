"""Make the tests import the myotact of this tree (src/), whatever is installed."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "src"))
