"""Verified certificates: sum-of-squares bounds and the LDL' pivots of M - mu I."""
