"""The sectorial fuzzy controller: its specification (:mod:`.spec`), evaluation in NumPy and CasADi
(:mod:`.evaluate`), the paper's design guidelines (:mod:`.guidelines`), the exact constants of
Properties 3-8 (:mod:`.constants`) and control-surface plots (:mod:`.plot`)."""
