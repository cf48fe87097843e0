"""Heuristics: the paper's CLE and SM (Theorem 2), and stronger ones."""
