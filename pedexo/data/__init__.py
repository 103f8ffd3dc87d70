"""Packaged data files (normative gait of children, Schwartz et al. 2008)."""
