"""Off-road vehicle optimisation workbench (Taghavifar & Mardani, 2017)."""

__version__ = "0.1.0"
