"""Measuring policies: ./bob eval, eval-switches, eval-styles, strike-check."""
