"""``sos``: sum-of-squares certificates on the cos/sin lift (placeholder until implemented)."""

from __future__ import annotations
