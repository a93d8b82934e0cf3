"""What the tests share: the checkout's root, FMI helpers (fmi.py), the standalone FMUs'
hosts and wine (standalone.py), cranes with known answers (cranes.py)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
