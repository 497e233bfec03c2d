import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # test helpers (fourbar.py)
sys.path.insert(0, str(HERE.parent / "tools"))  # test and tool support (headless_chromium.py)
